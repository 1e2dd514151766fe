# "Accurate" baseline, time and force: -(D - d)/D * max(exp(0.02 (f - 30)), exp(0.5 (m - 1))),
# plus r1 (facts.md section 3).
kind: time_force
success_bonus: true
failure_penalty: 0.0
