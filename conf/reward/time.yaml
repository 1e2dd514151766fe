# "Accurate" baseline, assembly time only: -(D - d)/D per step (facts.md section 3), plus r1.
kind: time
success_bonus: true
failure_penalty: auto    # subtracted when a safety limit ends the episode (the paper has none:
                         # without it tripping a limit pays best). auto = 1 / (1 - gamma) (per-step
                         # rewards >= -1): 20 at agent.gamma 0.95. Or a number >= 0; 0 is the
                         # paper as written (mddpg/rewards/factory.py)
