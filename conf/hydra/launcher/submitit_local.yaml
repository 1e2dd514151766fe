# Submitit on this machine: every job of a sweep is a separate process started by submitit, as
# on Slurm but without a cluster (all at once). For testing the Slurm route (tests/cluster/):
#   mddpg-train -m seed=0,1 train.episodes=3 hydra/launcher=submitit_local
# Submitit's files (stdout, stderr of each job) go to <sweep folder>/.submitit/<job id>/. Needs
# the cluster extra: pip install 'mddpg[cluster]'. Hydra's submitit launcher
# (hydra-submitit-launcher); this file sets its built-in config of the same name (the same keys;
# Hydra checks them against its types) to the resources of submitit_slurm.yaml.
_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
timeout_min: 30       # minutes; the job is stopped after that
cpus_per_task: 1
gpus_per_node: null
tasks_per_node: 1
mem_gb: 2
nodes: 1
name: ${hydra.job.name}
stderr_to_stdout: false
