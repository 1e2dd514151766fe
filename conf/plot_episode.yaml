# mddpg-plot-episode: forces, moments and depth over one episode (like the paper's Figs. 11-12)
defaults:
  - task: dual_peg        # the config group conf/task/ (ignored with run=)
  - _self_

controller: paper_sim     # a table in rules/controller/, or null for zero pose increments
start: random             # random | robustness | exact
pose: null                # [Px, Py, Pz, Ox, Oy, Oz]: an exact start pose
seed: 0
run: null                 # a training run folder: its policy next to the P controller
out: episode.png          # a file name ending in .png, written into the Hydra run folder with a .csv

hydra:
  searchpath:
    - file://${mddpg_root:}
  job:
    chdir: false
  run:
    dir: outputs/plot_episode/${now:%Y-%m-%d_%H-%M-%S-%f}
