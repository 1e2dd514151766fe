# No exploration: the deterministic actor.
# Numbers (bounds, rates, the readings of Eqs. 13 and 17/19) come from exploration_rules,
# rules/exploration/<name>.yaml (select with rules/exploration@exploration_rules=<name>).
kind: none
