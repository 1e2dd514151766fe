# mddpg-plot-episode: forces, moments and depth over one episode (like the paper's Figs. 11-12)
defaults:
  - task: dual_peg        # the config group conf/task/ (with run=, the run's own: task= refused)
  - _self_

controller: paper_sim     # a table in rules/controller/, or null for zero pose increments
                          # (with run=, the run's own: controller= refused)
start: random             # random | robustness | exact
pose: null                # [Px, Py, Pz, Ox, Oy, Oz]: an exact start pose
seed: 0
run: null                 # a training run folder: its policy next to the P controller, both
                          # with the task and controller the run was trained with
out: episode.png          # a file name ending in .png, written into the Hydra run folder with a .csv

hydra:
  job:
    chdir: false
  output_subdir: ${mddpg_output_subdir:null,${hydra.runtime.output_dir},${hydra.mode}}  # not a run's folder
  run:
    dir: ${mddpg_new_dir:outputs/plot_episode/${now:%Y-%m-%d_%H-%M-%S-%f}}
