# The study behind each row of the current results table (`make results` reads it; every
# number comes from the files it names). study: an archived report folder; runs: that
# preset's runs in its runs/ (a glob); evaluation and split: the held-out evaluation of
# held_out_stats.csv; baselines: the folder of <policy>/episodes.csv measured on the same
# episodes; also: further splits of the same evaluation to show beside it.
- preset: "`quickstart` (`make run`)"
  study: quickstart_backends
  runs: dsac_ae-focal-shaped-fork-image-seed*
  group: algo=dsac_ae / aux_loss=focal / reward=shaped / phantom=fork / obs=image
  evaluation: paper-best-seed20000-episodes20
  baselines: runs/baselines-pybullet
- preset: "`quickstart backend=mujoco`"
  study: quickstart_backends
  runs: dsac_ae-focal-shaped-fork-image-backend_mujoco-seed*
  group: algo=dsac_ae / aux_loss=focal / reward=shaped / phantom=fork / obs=image / backend=mujoco
  evaluation: paper-best-seed20000-episodes20
  baselines: runs/baselines-mujoco
- preset: "`fig1_state backend=mujoco`"
  study: fig1_state_backends
  runs: sac_discrete-none-shaped-fig1-state-backend_mujoco-seed*
  group: algo=sac_discrete / aux_loss=none / reward=shaped / phantom=fig1 / obs=state / backend=mujoco
  evaluation: paper-best-seed20000-episodes20
  baselines: runs/baselines-mujoco
- preset: "`arch_state backend=mujoco`"
  study: arch_state_mujoco
  runs: sac_discrete-none-shaped-arch-state-seed*
  evaluation: paper-best-seed20000-episodes20
  baselines: runs/baselines-mujoco
- preset: "`zero_shot`: 24 anatomies never seen in training"
  study: zero_shot
  runs: sac_discrete-none-shaped-set_mixed_train-state-seed*
  evaluation: split-selected_on_val
  split: test
  also: [train]
  baselines: runs/baselines
- preset: "`zero_shot_continuous`: the same split, continuous SAC"
  study: zero_shot_continuous
  runs: sac-none-path_following-set_mixed_train-state-seed*
  evaluation: split-selected_on_val
  split: test
  also: [train]
  baselines: runs/baselines
- preset: "`zero_shot_image train.total_steps=10000`: the same split from 64 px images"
  study: zero_shot_image
  runs: dsac_ae-focal-shaped-set_mixed_train-image-seed*
  evaluation: split-selected_on_val-episodes1
  split: test
  also: [train]
  baselines: runs/baselines
- preset: "`thesis_split budget=cpu backend=mujoco` (30k steps): 5 unseen Y-fork trees"
  study: thesis_split
  runs: sac-none-path_following-set_train-state-seed*
  evaluation: split-selected_on_val-episodes5-targets_per_anatomy5-max_steps1000
  split: test
  also: [train]
  baselines: runs/baselines
