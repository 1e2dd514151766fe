# "Accurate" baseline, assembly time only: -(D - d)/D per step (facts.md section 3), plus r1.
kind: time
success_bonus: true
failure_penalty: 0.0
