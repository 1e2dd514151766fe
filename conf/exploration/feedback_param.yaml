# Feedback parameter-space noise, Section IV-B (Eqs. 15-20).
# Numbers (bounds, rates, the readings of Eqs. 13 and 17/19) come from exploration_rules,
# rules/exploration/<name>.yaml (select with rules/exploration@exploration_rules=<name>).
kind: feedback_param
