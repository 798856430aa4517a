# Composed by every vasctk command; pick one option per group on the command line,
# e.g. `vasctk train algo=dsac_ae reward=dense phantom=fig8 seed=3`.
defaults:
  - schema/command: experiment  # the root schema (vasctk/config/store.py)
  - phantom: fig1
  - backend: pybullet
  - obs: image
  - action: discrete
  - reward: full
  - algo: dsac_ae
  - eval: paper
  - optional experiment: null
  - budget: paper  # after experiment, so budget=cpu can scale a preset down
  - optional budget_recipe: ${budget}_${algo}_${obs}  # how a budget trains this learner
  - optional budget_phantom: ${budget}_${phantom}  # and what it changes on this phantom
  - _self_

hydra:
  # a single job's run directory is set by each command (vasctk/cli/entry.py: RUN_DIR,
  # outputs/<date>/<time> unless its results go elsewhere); a sweep's jobs go here
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  callbacks:
    # a parallel sweep signalled stops its workers, each saving last.pt (vasctk/train/sweep_signals.py)
    forward_signals:
      _target_: vasctk.train.sweep_signals.ForwardSignalsToWorkers
    # a config that cannot run is refused before any directory is written (vasctk/config/refuse.py)
    refuse:
      _target_: vasctk.config.refuse.RefuseBeforeWriting
