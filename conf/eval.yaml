# mddpg-eval: test a trained run against the P controller alone on the same start poses.
#   mddpg-eval run=outputs/train/<run folder>                    # 50 random starts (the paper)
#   mddpg-eval run=outputs/train/<run folder> start=robustness   # the robustness test
# Results go to <run folder>/eval/<start>_<time>/: eval_<start>_episodes.csv, _summary.csv/.txt,
# _forces.png.
#   mddpg-eval env=robot run=<run folder> robot.port=50010       # on a robot (search starts)
defaults:
  - env: null            # robot: evaluate on a robot (conf/env/robot.yaml); null: the run's env
  - _self_

run: null
episodes: 50
start: ${oc.select:eval.start,random}   # random | robustness | search | exact (with pose);
                         # env=robot: search (a robot has no random starts)
pose: null               # for start=exact: [Px, Py, Pz, Ox, Oy, Oz] (mm, deg)
seed: 12345

hydra:
  job:
    chdir: false
  output_subdir: ${mddpg_output_subdir:null,${hydra.runtime.output_dir},${hydra.mode}}  # not a run's folder
  run:
    dir: ${mddpg_new_dir:${mddpg_eval_dir:${run}}/eval/${start}_${now:%Y-%m-%d_%H-%M-%S-%f}}  # in the run
