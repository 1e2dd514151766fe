"""Evaluations per second of the fuzzy reward cascade (rules/reward/paper.yaml: 75 rules, product
AND), against pyfuzzylite and scikit-fuzzy in the same run, on the same inputs.

- mddpg: the scalar call (one set of Python floats) and batches of 1e3 and 1e6;
- pyfuzzylite: the same tables as three Takagi-Sugeno engines (Constant consequents, product
  conjunction, no aggregation, weighted average), one value and vectorised batches; the maximum
  difference to ours is printed (it computes the same function);
- scikit-fuzzy's control module: a *Mamdani approximation* of the same tables (each consequent a
  narrow triangular output term, min implication, max aggregation, centroid), so its outputs
  differ from ours; it is slow and is timed on fewer inputs (1e3, or 200 with --quick).

Run: ``/work/venv/bin/python bench/fuzzy.py`` (``--quick`` for a short run).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mddpg.fuzzy import RuleSystem, load_rule_system  # noqa: E402

TABLE = Path(__file__).resolve().parents[1] / "rules" / "reward" / "paper.yaml"


# ---------------------------------------------------------------------- timing
def best_time(fn: Callable[[], object], repeats: int, min_seconds: float = 0.2) -> float:
    """Best wall time of one call of ``fn`` over ``repeats`` rounds (each at least
    ``min_seconds`` long, the calls in it averaged)."""
    best = math.inf
    for _ in range(repeats):
        calls, t0 = 0, time.perf_counter()
        while True:
            fn()
            calls += 1
            spent = time.perf_counter() - t0
            if spent >= min_seconds:
                break
        best = min(best, spent / calls)
    return best


def time_scalar_calls(fn: Callable[[int], object], n: int, repeats: int) -> float:
    """Best mean time of ``fn(k)`` for k in range(n), over ``repeats`` rounds (after a warm-up)."""
    for k in range(min(n, 200)):
        fn(k)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(n):
            fn(k)
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def make_inputs(system: RuleSystem, n: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {name: rng.uniform(*system.variables[name].universe, n) for name in system.inputs}


# ---------------------------------------------------------------------- pyfuzzylite
class FuzzyliteReward:
    """The rule system as pyfuzzylite Takagi-Sugeno engines, one per rule set."""

    def __init__(self, system: RuleSystem) -> None:
        import fuzzylite as fl

        self.system = system
        self.engines = {}
        for name, rule_set in system.sets.items():
            engine = fl.Engine(name=name)
            for v in rule_set.inputs:
                var = system.variables[v]
                terms = [fl.Trapezoid(t, s.a, s.b, s.c, s.d) for t, s in var.terms.items()]
                engine.input_variables.append(
                    fl.InputVariable(
                        name=v,
                        minimum=var.universe[0],
                        maximum=var.universe[1],
                        lock_range=True,
                        terms=terms,
                    )
                )
            consequents = rule_set.consequents * rule_set.scale
            engine.output_variables.append(
                fl.OutputVariable(
                    name="y",
                    aggregation=None,
                    defuzzifier=fl.WeightedAverage("TakagiSugeno"),
                    terms=[fl.Constant(f"r{k}", float(c)) for k, c in enumerate(consequents)],
                )
            )
            conjunction = fl.AlgebraicProduct() if rule_set.and_op == "product" else fl.Minimum()
            block = fl.RuleBlock(
                name="rules", conjunction=conjunction, implication=None, activation=fl.General()
            )
            for k, row in enumerate(rule_set.antecedents):
                cond = " and ".join(
                    f"{v} is {system.variables[v].term_names[i]}"
                    for v, i in zip(rule_set.inputs, row, strict=True)
                )
                block.rules.append(fl.Rule.create(f"if {cond} then y is r{k}", engine))
            engine.rule_blocks.append(block)
            self.engines[name] = engine

    def __call__(self, inputs: dict[str, np.ndarray]) -> np.ndarray:
        known = dict(inputs)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for name, engine in self.engines.items():  # the system's sets are in cascade order
                for var in engine.input_variables:
                    var.value = known[var.name]
                engine.process()
                known[name] = engine.output_variable("y").value
        return np.asarray(known[self.system.output], dtype=float)


# ---------------------------------------------------------------------- scikit-fuzzy
class SkfuzzyMamdaniReward:
    """A Mamdani approximation of the rule system in scikit-fuzzy's control module: each scaled
    consequent becomes a narrow triangle on a fine output universe, defuzzified by centroid."""

    def __init__(self, system: RuleSystem, points: int = 401, half_width: float = 0.005) -> None:
        import skfuzzy as fuzz
        from skfuzzy import control as ctrl

        self.system = system
        self.sims = {}
        for name, rule_set in system.sets.items():
            antecedents = {}
            for v in rule_set.inputs:
                var = system.variables[v]
                lo, hi = var.universe
                ant = ctrl.Antecedent(np.linspace(lo, hi, points), v)
                margin = hi - lo
                for t, s in var.terms.items():  # shoulders: corners pushed outside the universe
                    a = s.a if math.isfinite(s.a) else lo - margin
                    b = s.b if math.isfinite(s.b) else lo - margin
                    c = s.c if math.isfinite(s.c) else hi + margin
                    d = s.d if math.isfinite(s.d) else hi + margin
                    ant[t] = fuzz.trapmf(ant.universe, [a, b, c, d])
                antecedents[v] = ant
            values = sorted(set((rule_set.consequents * rule_set.scale).round(12).tolist()))
            lo, hi = values[0] - 5 * half_width, values[-1] + 5 * half_width
            out = ctrl.Consequent(np.linspace(lo, hi, 4001), "y", defuzzify_method="centroid")
            labels = {}
            for k, c in enumerate(values):
                labels[c] = f"c{k}"
                out[f"c{k}"] = fuzz.trimf(out.universe, [c - half_width, c, c + half_width])
            and_func = np.multiply if rule_set.and_op == "product" else np.fmin
            rules = []
            for row, c in zip(rule_set.antecedents, rule_set.consequents, strict=True):
                terms = [
                    antecedents[v][system.variables[v].term_names[i]]
                    for v, i in zip(rule_set.inputs, row, strict=True)
                ]
                cond = terms[0]
                for t in terms[1:]:
                    cond = cond & t
                label = labels[round(float(c * rule_set.scale), 12)]
                rules.append(ctrl.Rule(cond, out[label], and_func=and_func))
            self.sims[name] = (
                ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=False),
                rule_set.inputs,
            )

    def __call__(self, inputs: dict[str, np.ndarray]) -> np.ndarray:
        known = {n: np.asarray(v, dtype=float) for n, v in inputs.items()}
        for name, (sim, names) in self.sims.items():
            for v in names:
                sim.input[v] = known[v]
            sim.compute()
            known[name] = np.asarray(sim.output["y"], dtype=float)
        return known[self.system.output]


# ---------------------------------------------------------------------- the run
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short run: smaller batches")
    args = parser.parse_args(argv)
    quick = args.quick
    big = 100_000 if quick else 1_000_000
    n_scalar = 2_000 if quick else 20_000
    n_fl_scalar = 100 if quick else 500
    n_sk = 200 if quick else 1_000
    repeats = 2 if quick else 3

    system = load_rule_system(TABLE)
    inputs = make_inputs(system, big)
    small = {n: v[:1000] for n, v in inputs.items()}
    floats = [{n: float(v[k]) for n, v in inputs.items()} for k in range(n_scalar)]
    rows: list[tuple[str, str, float, float | None]] = []  # engine, batch, s/eval, ratio

    t_ours_1 = time_scalar_calls(lambda k: system.evaluate(floats[k]), n_scalar, repeats)
    rows.append(("mddpg (scalar call)", "1", t_ours_1, None))
    t_ours_1k = best_time(lambda: system.evaluate(small), repeats) / 1000
    rows.append(("mddpg", "1e3", t_ours_1k, None))
    t0 = time.perf_counter()
    ours_big = system.evaluate(inputs)
    t_ours_big = time.perf_counter() - t0
    for _ in range(repeats - 1):
        t0 = time.perf_counter()
        system.evaluate(inputs)
        t_ours_big = min(t_ours_big, time.perf_counter() - t0)
    t_ours_big /= big
    rows.append(("mddpg", f"{big:.0e}".replace("+0", ""), t_ours_big, None))

    fl_engine = FuzzyliteReward(system)
    one = [{n: np.array([float(v[k])]) for n, v in inputs.items()} for k in range(n_fl_scalar)]
    t_fl_1 = time_scalar_calls(lambda k: fl_engine(one[k]), n_fl_scalar, 1)
    rows.append(("pyfuzzylite (one value)", "1", t_fl_1, t_fl_1 / t_ours_1))
    t_fl_1k = best_time(lambda: fl_engine(small), repeats) / 1000
    rows.append(("pyfuzzylite", "1e3", t_fl_1k, t_fl_1k / t_ours_1k))
    t0 = time.perf_counter()
    fl_big = fl_engine(inputs)
    t_fl_big = (time.perf_counter() - t0) / big
    rows.append(("pyfuzzylite", f"{big:.0e}".replace("+0", ""), t_fl_big, t_fl_big / t_ours_big))
    fl_diff = float(np.max(np.abs(fl_big - ours_big)))

    sk_engine = SkfuzzyMamdaniReward(system)
    sk_inputs = {n: v[:n_sk] for n, v in inputs.items()}
    t0 = time.perf_counter()
    sk_out = sk_engine(sk_inputs)
    t_sk = (time.perf_counter() - t0) / n_sk
    rows.append(("scikit-fuzzy (Mamdani approximation)", f"{n_sk:g}", t_sk, t_sk / t_ours_1k))
    sk_diff = float(np.max(np.abs(sk_out - ours_big[:n_sk])))

    import fuzzylite
    import skfuzzy

    print(
        f"fuzzy reward cascade {TABLE.relative_to(TABLE.parents[2])}: {system.n_rules} rules, "
        f"product AND, inputs {', '.join(system.inputs)} (uniform over their universes)"
    )
    print(
        f"numpy {np.__version__}, pyfuzzylite {fuzzylite.__version__}, "
        f"scikit-fuzzy {skfuzzy.__version__}{'   (--quick)' if quick else ''}"
    )
    print()
    header = f"{'engine':<44} {'batch':>6} {'evals/s':>12} {'us/eval':>10} {'ours faster by':>15}"
    print(header)
    print("-" * len(header))
    for engine, batch, seconds, ratio in rows:
        ratio_txt = "" if ratio is None else f"{ratio:,.1f}x"
        print(
            f"{engine:<44} {batch:>6} {1 / seconds:>12,.0f} {seconds * 1e6:>10.3f} {ratio_txt:>15}"
        )
    print()
    print(
        "'ours faster by': the other engine's time per evaluation over mddpg's at the same batch "
        "size (scikit-fuzzy, timed on fewer inputs as it is slow: over mddpg's at 1e3)."
    )
    print(f"max |pyfuzzylite - mddpg| over the {big:,} inputs: {fl_diff:.2e} (the same function)")
    print(
        f"max |scikit-fuzzy - mddpg| over {n_sk} inputs: {sk_diff:.3f} "
        "(a Mamdani approximation, not the same function)"
    )
    print(
        f"targets: >= 2,000,000 evals/s at {big:,}: {'met' if 1 / t_ours_big >= 2e6 else 'MISSED'}"
        f" ({1 / t_ours_big:,.0f}); <= 30 us per scalar call: "
        f"{'met' if t_ours_1 * 1e6 <= 30 else 'MISSED'} ({t_ours_1 * 1e6:.1f} us)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
