# The exploration bounds tuned by `mddpg-train -m exp=tune_exploration variant=robot_fuzzy`
# (Optuna TPE, 8 trials, objective: IQM of the last-100 training episodes' steps over 3 seeds).
# On 10 held-out seeds (100-109, robot_fuzzy) they beat paper.yaml's: last-100 steps 32.10 vs
# 32.67, paired difference 0.57 [0.49, 0.65]. Not checked on dual_peg, so paper.yaml keeps the
# defaults: select these with rules/exploration@exploration_rules=tuned_robot.
# Bounds and rates of the exploration strategies (Section IV). The paper names B_sigma, B_mu,
# theta (update rate) and epsilon but gives no values; where a number is not from the paper it
# says so. Initial scales are from the authors' code (facts.md section 3).
# Every key is required. Checked (mddpg/exploration/bounds.py): finite numbers; dt > 0 and
# theta * dt < 2 (else no or diverging OU noise); 0 < sigma_min <= sigma_init <= sigma_max;
# b_sigma, b_mu, epsilon >= 0; factor > 1; target_distance > 0; 0 < update_rate <= 1.
action_noise:                # OU noise in action space (Section IV-A), on the policy's output a
  theta: 0.15                # OU mean reversion (authors' code: "xi" in the paper)
  dt: 0.01                   # OU time step (authors' code)
  sigma_init: 0.2            # authors' code
  sigma_min: 0.01            # exploration bounds: sigma stays in [sigma_min, sigma_max]; our choice
  sigma_max: 0.4             # our choice (2 b)
  b_sigma: 0.0423            # tuned (exp=tune_exploration on robot_fuzzy); paper.yaml: 0.005
  b_mu: 0.0798               # tuned; paper.yaml: 0.05
  sigma_rule: centred        # Eq. 13 reading: 'centred' (sigmoid - 0.5, the prose) or 'as_written'
param_noise:                 # parameter-space noise (Section IV-B), on the actor's weights
  sigma_init: 0.15           # authors' code, simulation (0.2 on the robot)
  sigma_min: 0.001           # exploration bounds; our choice
  sigma_max: 1.0             # our choice
  factor: 1.01               # Eq. 17
  target_distance: 0.05      # delta for plain adaptive parameter noise (no feedback); our choice
  update_rate: 0.0766        # tuned; paper.yaml: 0.02
  epsilon: 0.0114            # tuned; paper.yaml: 0.01
  delta_rule: prose          # Eqs. 17/19 reading: 'prose' (better than average -> less noise) or 'as_written'
