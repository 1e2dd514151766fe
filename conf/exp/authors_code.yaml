# @package _global_
# The authors' published code as one experiment: their simulator values, P controller gains,
# fuzzy reward (min AND, tables as published) and critic L2. `mddpg-train exp=authors_code`
defaults:
  - override /task: dual_peg_authors
  - override /rules/reward@reward_rules: authors_code
  - override /rules/controller@controller: authors_code

agent:
  critic_l2: 1.0e-2
