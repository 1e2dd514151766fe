# Transfer (issue 9, item 7): the task variants of exp=transfer trained from a dual_peg policy
# against the same variants from scratch. Side a names the source run: put yours there, e.g.
#   mddpg-train -m exp=transfer init_from=null,<run>/seed_0
#   mddpg-report 'runs=[multirun/train/<time>]' claims=docs/results/transfer/claims_transfer.yaml
# (the numbers in docs/results/transfer/ come from the source /work/runs/paper/12/seed_0: the
# sim_fuzzy_feedback variant of exp=paper, seed 0).
description: >-
  Transfer from a dual_peg policy (init_from) against training from scratch, per task variant
  (three pegs, four pegs, chamfered holes, the robot-like task), 300 episodes each.

metrics:
  to_90:
    source: train
    column: success
    episodes: to_threshold
    reach: above
    threshold: 0.9
    window: 20
    better: lower
    label: episodes until the 20-episode success rate reaches 0.9
  speed_steps:
    source: train
    column: steps
    episodes: all
    better: lower
    label: training steps, mean over all episodes (speed)
  final_steps:
    source: train
    column: steps
    episodes: last
    n: 50
    better: lower
    label: training steps, last 50 episodes
  test_success:
    source: eval
    column: success
    better: higher
    aggregate: mean

claims:
  - id: T1
    figure: future work
    statement: >-
      A policy learnt on dual_peg reaches a 90 % success rate on a new task in fewer episodes
      than training from scratch.
    comparisons:
      - metric: to_90
        a: {init_from: /work/runs/paper/12/seed_0}
        b: {init_from: null}
  - id: T2
    figure: future work
    statement: >-
      Starting from the dual_peg policy, training is faster (fewer steps over all episodes) and
      ends at least as well (last-50 steps, test success) as from scratch.
    comparisons:
      - metric: speed_steps
        a: {init_from: /work/runs/paper/12/seed_0}
        b: {init_from: null}
      - metric: final_steps
        a: {init_from: /work/runs/paper/12/seed_0}
        b: {init_from: null}
        expect: not_worse
        margin: 0.5
      - metric: test_success
        a: {init_from: /work/runs/paper/12/seed_0}
        b: {init_from: null}
        expect: not_worse
        margin: 0.02
