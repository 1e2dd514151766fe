# Ray: every job of a sweep is one Ray task with 1 CPU and 2 GiB of memory reserved.
#   mddpg-train -m seed=0,1,2,3 hydra/launcher=ray              # see ray.init.address below
#   mddpg-train -m seed=0,1,2,3 hydra/launcher=ray hydra.launcher.ray.init.address=ray://head:10001
# The command blocks until every job has finished. The runs are written by Ray's workers,
# relative to the folder where `ray start` ran on their node: on a Ray cluster give an absolute
# sweep folder on a file system the nodes share (hydra.sweep.dir=/shared/multirun/fig7).
# Needs the cluster extra: pip install 'mddpg[cluster]'. Hydra's Ray launcher
# (hydra-ray-launcher, its `ray` config, not `ray_aws`); this file sets its built-in config of
# the same name (the same keys; Hydra checks them against its types).
_target_: hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher
ray:
  init:               # keyword arguments of ray.init
    # null: the Ray instance of RAY_ADDRESS, else the one `ray start` started on this machine,
    # else a new Ray instance on this machine for this command (stopped at its end);
    # auto: an existing instance only; host:port or ray://host:10001: that one
    address: null
    # null: Ray's own default. The launcher would otherwise set 75 MB, which ray.init refuses
    # when it joins an existing instance (`ray start`, RAY_ADDRESS).
    object_store_memory: null
  remote:             # options of ray.remote for each job
    num_cpus: 1       # a run trains with train.threads (1) torch thread
    memory: 2147483648  # bytes (2 GiB); a default run peaks at about 0.3 GB
