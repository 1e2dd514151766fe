# Feedback action-space noise, Section IV-A (Eqs. 11-14).
# Numbers (bounds, rates, the readings of Eqs. 13 and 17/19) come from exploration_rules,
# rules/exploration/<name>.yaml (select with rules/exploration@exploration_rules=<name>).
kind: feedback_ou
