# r = r1 + r2 (Eq. 8): r2 from the fuzzy rule table `reward_rules` (rules/reward/, chosen with
# rules/reward@reward_rules=<name>), r1 = 1 - K/K_max on success (Eq. 9).
kind: fuzzy
success_bonus: true
failure_penalty: 20.0    # when a safety limit ends the episode; the paper has none (see
                         # mddpg/rewards/base.py: without it tripping a limit pays best)
