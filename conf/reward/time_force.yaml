# "Accurate" baseline, time and force: -(D - d)/D * max(exp(0.02 (f - 30)), exp(0.5 (m - 1))),
# plus r1 (facts.md section 3).
kind: time_force
success_bonus: true
failure_penalty: 20.0    # when a safety limit ends the episode; the paper has none (see
                         # mddpg/rewards/base.py: without it tripping a limit pays best)
