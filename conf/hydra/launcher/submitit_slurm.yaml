# Slurm: every job of a sweep is one task of a Slurm job array, submitted by submitit.
#   mddpg-train -m exp=fig7 hydra/launcher=submitit_slurm
#   mddpg-train -m exp=fig7 hydra/launcher=submitit_slurm hydra.launcher.partition=cpu
#   mddpg-train -m exp=fig7 hydra/launcher=submitit_slurm hydra.launcher.timeout_min=120
# The command blocks until every job has finished (run it in tmux/screen, or on a login node
# where long commands are allowed); the runs land in the sweep folder (multirun/train/<time>/<n>/)
# of the working directory, which must be on a file system the nodes share, and so must the
# Python environment. Submitit's own files (sbatch script, stdout, stderr of each job) go to
# <sweep folder>/.submitit/<job id>/. Needs the cluster extra: pip install 'mddpg[cluster]'.
# Hydra's submitit launcher (hydra-submitit-launcher); this file sets its built-in config of the
# same name (the same keys; Hydra checks them against its types), sized for one training run:
#   - 1 task with 1 CPU: a run trains with train.threads (1) torch thread;
#   - 2 GB of memory: a default run peaks at about 0.3 GB (measured, see the README);
#   - 30 minutes: a default 1000-episode run takes about 1 minute (training and the final
#     evaluation) on a loaded 2-core machine, a job of exp=fig7 (20 seeds in lockstep) a few
#     minutes; raise it for longer runs (train.episodes) or slower nodes.
_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
timeout_min: 30       # minutes (sbatch --time)
cpus_per_task: 1
gpus_per_node: null
tasks_per_node: 1
mem_gb: 2             # GB per node, i.e. per job (sbatch --mem)
nodes: 1
name: ${hydra.job.name}
stderr_to_stdout: false
partition: null       # your cluster's partition, e.g. hydra.launcher.partition=cpu
qos: null
comment: null
constraint: null
exclude: null
gres: null
cpus_per_gpu: null
gpus_per_task: null
mem_per_gpu: null
mem_per_cpu: null
account: null         # the account to charge, where the cluster asks for one
signal_delay_s: 120   # submitit's warning signal (USR1) before the time limit
max_num_timeout: 0    # no resubmission on timeout: continue a timed-out run with resume=<run>
additional_parameters: {}   # other sbatch options, e.g.
                            # +hydra.launcher.additional_parameters.mail-type=END
array_parallelism: 256      # jobs of the array running at once
setup: null           # shell lines run before the job, e.g. ["module load python/3.11"]
