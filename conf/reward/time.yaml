# "Accurate" baseline, assembly time only: -(D - d)/D per step (facts.md section 3), plus r1.
kind: time
success_bonus: true
failure_penalty: 20.0    # when a safety limit ends the episode; the paper has none (see
                         # mddpg/rewards/base.py: without it tripping a limit pays best)
