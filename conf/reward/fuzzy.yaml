# r = r1 + r2 (Eq. 8): r2 from the fuzzy rule table `reward_rules` (rules/reward/, chosen with
# rules/reward@reward_rules=<name>), r1 = 1 - K/K_max on success (Eq. 9).
kind: fuzzy
success_bonus: true
failure_penalty: auto    # subtracted when a safety limit ends the episode (the paper has none:
                         # without it tripping a limit pays best). auto = -r_min / (1 - gamma),
                         # r_min the table's smallest output (-1): 20 at agent.gamma 0.95. Or a
                         # number >= 0; 0 is the paper as written (mddpg/rewards/factory.py)
