# The paper's claims as this project reads them (issue 9: C1-C4), plus the robot figure's two
# comparisons (C5, C6), each tested by comparisons of run scores (schema: mddpg/report/claims.py;
# verdict rule: mddpg/report/verdicts.py, stated in every report).
#   mddpg-report 'runs=[multirun/train/<time>]'              # claims=paper is the default
# Sides select variants by the runs' composed configs (.hydra/config.yaml): reward.kind (fuzzy,
# time, time_force), exploration.kind (none, ou, param, feedback_ou, feedback_param, feedback),
# task.name (dual_peg: the paper's simulation; dual_peg_robot: the robot-like task),
# controller.mode (multiplicative: Eq. 7; residual). A list means any of its values.
# Returns are left out: the rewards' scales differ, so their sums cannot be compared.
# Margins of not_worse are our choice (the paper gives none): 0.5 steps per episode (about 3 %
# of the ~17 steps the dual_peg policies end at), 0.02 of a success rate (one test of 50).
description: >-
  The paper's claims (Xu et al. 2019, Section V and VI) as comparisons of seeds: C1-C4 from
  issue 9, C5-C6 from the robot figure (Fig. 10), on the simulated robot-like task.

metrics:
  speed_steps:
    source: train
    column: steps
    episodes: all          # the mean over all training episodes: the area under the curve
    better: lower
    label: training steps, mean over all episodes (speed)
  speed_success:
    source: train
    column: success
    episodes: all
    better: higher
    label: training success rate, all episodes (speed)
  final_steps:
    source: train
    column: steps
    episodes: last         # the last last_n episodes (conf/report.yaml)
    better: lower
  test_success:
    source: eval           # the run's own eval.start (dual_peg: random; dual_peg_robot: search)
    column: success
    better: higher
    aggregate: mean        # the success rate over all runs' tests
    label: test success rate (mean over runs)
  test_steps:
    source: eval
    column: steps
    better: lower
  test_force:
    source: eval
    column: peak_force
    better: lower
  test_moment:
    source: eval
    column: peak_moment
    better: lower
  robust_success:
    source: eval
    start: robustness      # eval_robustness_episodes.csv
    column: success
    better: higher
    aggregate: mean
    label: success rate from the robustness start
  robust_failure:
    source: eval
    start: robustness
    column: success
    better: lower          # "the P controller fails": a lower success rate is what is claimed
    aggregate: mean
    label: success rate from the robustness start (claimed low)

claims:
  - id: C1
    figure: Fig. 7
    statement: >-
      The fuzzy reward converges faster and to a better policy (fewer steps) than the accurate
      time-and-force reward, under OU action noise and under parameter noise.
    comparisons:
      - metric: speed_steps
        where: {task.name: dual_peg, exploration.kind: [ou, param]}
        a: {reward.kind: fuzzy}
        b: {reward.kind: time_force}
      - metric: speed_success
        where: {task.name: dual_peg, exploration.kind: [ou, param]}
        a: {reward.kind: fuzzy}
        b: {reward.kind: time_force}
      - metric: final_steps
        where: {task.name: dual_peg, exploration.kind: [ou, param]}
        a: {reward.kind: fuzzy}
        b: {reward.kind: time_force}

  - id: C2
    figure: Fig. 8
    statement: >-
      Feedback exploration (action space, parameter space, both) at least matches its plain
      counterpart and the no-noise baseline (the paper: it converges slightly faster).
    comparisons:
      - {metric: speed_steps, where: {task.name: dual_peg, reward.kind: fuzzy},
         a: {exploration.kind: feedback_ou}, b: {exploration.kind: ou},
         expect: not_worse, margin: 0.5}
      - {metric: speed_steps, where: {task.name: dual_peg, reward.kind: fuzzy},
         a: {exploration.kind: feedback_param}, b: {exploration.kind: param},
         expect: not_worse, margin: 0.5}
      - {metric: speed_steps, where: {task.name: dual_peg, reward.kind: fuzzy},
         a: {exploration.kind: [feedback, feedback_ou, feedback_param]},
         b: {exploration.kind: none}, expect: not_worse, margin: 0.5}
      - {metric: final_steps, where: {task.name: dual_peg, reward.kind: fuzzy},
         a: {exploration.kind: feedback_ou}, b: {exploration.kind: ou},
         expect: not_worse, margin: 0.5}
      - {metric: final_steps, where: {task.name: dual_peg, reward.kind: fuzzy},
         a: {exploration.kind: feedback_param}, b: {exploration.kind: param},
         expect: not_worse, margin: 0.5}
      - {metric: final_steps, where: {task.name: dual_peg, reward.kind: fuzzy},
         a: {exploration.kind: [feedback, feedback_ou, feedback_param]},
         b: {exploration.kind: none}, expect: not_worse, margin: 0.5}

  - id: C3
    figure: Figs. 10, 11
    statement: >-
      The trained policy (fuzzy reward, feedback exploration) succeeds in all of 50 tests from
      the training's start condition, in fewer steps and with lower contact forces and moments
      than the P controller alone.
    traces: true
    comparisons:
      - label: test success rate against all tests (1.0)
        metric: test_success
        where: {reward.kind: fuzzy, exploration.kind: feedback, controller.mode: multiplicative}
        a: {policy: mddpg}
        b: {value: 1.0}
        expect: not_worse
        margin: 0.02
      - metric: test_steps
        where: {reward.kind: fuzzy, exploration.kind: feedback, controller.mode: multiplicative}
        a: {policy: mddpg}
        b: {policy: p_controller}
      - metric: test_force
        where: {reward.kind: fuzzy, exploration.kind: feedback, controller.mode: multiplicative}
        a: {policy: mddpg}
        b: {policy: p_controller}
      - metric: test_moment
        where: {reward.kind: fuzzy, exploration.kind: feedback, controller.mode: multiplicative}
        a: {policy: mddpg}
        b: {policy: p_controller}

  - id: C4
    figure: Fig. 12
    statement: >-
      From the perturbed start (after the search, 1.0 deg about base Z and 0.1 mm along Y) the
      P controller alone fails and the trained policy succeeds, with either action composition.
    traces: true
    comparisons:
      - label: trained policy against the P controller
        metric: robust_success
        where: {task.name: dual_peg_robot, reward.kind: fuzzy, exploration.kind: feedback}
        a: {policy: mddpg}
        b: {policy: p_controller}
      - label: the P controller fails (success rate against 0)
        metric: robust_failure
        where: {task.name: dual_peg_robot, reward.kind: fuzzy, exploration.kind: feedback}
        a: {policy: p_controller}
        b: {value: 0.0}
        expect: not_worse
        margin: 0.02
      - label: the trained policy succeeds (success rate against 1.0, margin 0.1)
        metric: robust_success
        where: {task.name: dual_peg_robot, reward.kind: fuzzy, exploration.kind: feedback}
        a: {policy: mddpg}
        b: {value: 1.0}
        expect: not_worse
        margin: 0.1

  - id: C5
    figure: Fig. 10 (a, b)
    statement: >-
      On the robot, the fuzzy reward converges like the time-only accurate reward and better
      than the time-and-force reward, which cannot perform well.
    comparisons:
      - metric: speed_steps
        where: {task.name: dual_peg_robot, exploration.kind: feedback, controller.mode: multiplicative}
        a: {reward.kind: fuzzy}
        b: {reward.kind: time_force}
      - metric: final_steps
        where: {task.name: dual_peg_robot, exploration.kind: feedback, controller.mode: multiplicative}
        a: {reward.kind: fuzzy}
        b: {reward.kind: time_force}
      - metric: speed_steps
        where: {task.name: dual_peg_robot, exploration.kind: feedback, controller.mode: multiplicative}
        a: {reward.kind: fuzzy}
        b: {reward.kind: time}
        expect: not_worse
        margin: 0.5

  - id: C6
    figure: Fig. 10 (c, d)
    statement: >-
      On the robot, feedback exploration performs at least as well as plain OU action noise
      (the paper: slightly better) with the fuzzy reward.
    comparisons:
      - metric: speed_steps
        where: {task.name: dual_peg_robot, reward.kind: fuzzy, controller.mode: multiplicative}
        a: {exploration.kind: feedback}
        b: {exploration.kind: ou}
        expect: not_worse
        margin: 0.5
      - metric: final_steps
        where: {task.name: dual_peg_robot, reward.kind: fuzzy, controller.mode: multiplicative}
        a: {exploration.kind: feedback}
        b: {exploration.kind: ou}
        expect: not_worse
        margin: 0.5
