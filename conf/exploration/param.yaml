# Parameter-space noise with the usual adaptive sigma (d_p against a fixed target), no feedback.
# Numbers (bounds, rates, the readings of Eqs. 13 and 17/19) come from exploration_rules,
# rules/exploration/<name>.yaml (select with rules/exploration@exploration_rules=<name>).
kind: param
