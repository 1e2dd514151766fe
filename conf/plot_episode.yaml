# mddpg-plot-episode: forces, moments and depth over one episode (like the paper's Figs. 11-12)
task: dual_peg            # a name in conf/task/
controller: paper_sim     # a table in rules/controller/, or null for direct increments (zero action)
start: random             # random | robustness | exact
pose: null                # [Px, Py, Pz, Ox, Oy, Oz] for start: exact
seed: 0
out: episode.png          # written under the Hydra run directory
hydra:
  job:
    chdir: false
