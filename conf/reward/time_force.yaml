# "Accurate" baseline, time and force: -(D - d)/D * max(exp(0.02 (f - 30)), exp(0.5 (m - 1))),
# plus r1 (facts.md section 3).
kind: time_force
success_bonus: true
failure_penalty: auto    # subtracted when a safety limit ends the episode (the paper has none:
                         # without it tripping a limit pays best). auto = -r_min / (1 - gamma) with
                         # r_min = -max(exp(0.02 (F_lim - 30)), exp(0.5 (M_lim - 1))) at the task's
                         # episode.max_force / max_moment: 1097 / 0.05 = 21,900 on dual_peg (15 Nm).
                         # Or a number >= 0; 0 is the paper as written (mddpg/rewards/factory.py)
