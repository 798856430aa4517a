# Composed by every vasctk command; pick one option per group on the command line,
# e.g. `vasctk train algo=dsac_ae reward=dense phantom=fig8 seed=3`.
defaults:
  - config_schema
  - phantom: fig1
  - backend: pybullet
  - obs: image
  - action: discrete
  - reward: full
  - algo: dsac_ae
  - eval: paper
  - optional experiment: null
  - budget: paper  # after experiment, so budget=cpu can scale a preset down
  - _self_

hydra:
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
    subdir: ${hydra.job.num}
  job:
    chdir: false
