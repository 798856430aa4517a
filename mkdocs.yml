# The documentation site: `make docs` (built in CI by tests/test_docs.py, warnings as errors)
site_name: vasctk
site_description: RL for robot-assisted guidewire delivery, in simulation, on replays and on robots
repo_url: https://github.com/vasctk/vasctk
docs_dir: docs
site_dir: outputs/site
strict: true
# the published policy's plate evaluations are data beside it, read from the study page
not_in_nav: |
  results/zero_shot/policy/eval/**
theme:
  name: material
  features: [navigation.sections, content.code.copy]
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            docstring_style: sphinx
            members_order: source
            show_if_no_docstring: false
            heading_level: 2
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
nav:
  - Home: index.md
  - Gallery:
      - Phantoms: gallery/phantoms.md
      - Report figures: gallery/figures.md
  - Guides:
      - Training: guide/training.md
      - Evaluation, reports, export: guide/evaluation.md
      - Recordings and replay: guide/recordings.md
      - Simulators: guide/simulators.md
      - Wire physics: physics.md
      - Anatomies: anatomies.md
      - The real robot: robot.md
      - The papers' studies: guide/studies.md
      - Benchmarks: guide/benchmarks.md
      - Architecture: guide/architecture.md
      - What is guarded: guarded.md
  - Results:
      - Current results: results/index.md
      - Study log: results/history.md
      - Wire physics log: results/physics_log.md
      - Learning that works: results/learning.md
      - Current:
          - zero_shot: results/zero_shot/study.md
          - zero_shot report: results/zero_shot/report.md
          - zero_shot_continuous: results/zero_shot_continuous/report.md
          - zero_shot_image: results/zero_shot_image/report.md
          - thesis_split: results/thesis_split/report.md
          - quickstart_backends: results/quickstart_backends/report.md
          - fig1_state_backends: results/fig1_state_backends/report.md
          - arch_state_mujoco: results/arch_state_mujoco/report.md
          - quickstart_proximal6: results/quickstart_proximal6/report.md
          - quickstart_onnxruntime: results/quickstart_onnxruntime/report.md
          - fig1_state_proximal6: results/fig1_state_proximal6/report.md
          - fig1_image_proximal6: results/fig1_image_proximal6/report.md
          - fig1_continuous_proximal6: results/fig1_continuous_proximal6/report.md
          - arch_state: results/arch_state/report.md
          - arch_state_targets02: results/arch_state_targets02/report.md
          - side_branch_default_wire: results/side_branch_default_wire/report.md
          - fork_state: results/fork_state/report.md
          - paper_fig5_walls11: results/paper_fig5_walls11/report.md
          - paper_fig7a_walls11: results/paper_fig7a_walls11/report.md
          - paper_fig7b: results/paper_fig7b/report.md
          - paper_fig8: results/paper_fig8/report.md
      - Earlier measurements:
          - fig1_continuous_lr3e-4: results/fig1_continuous_lr3e-4/report.md
          - fig1_continuous_safe: results/fig1_continuous_safe/report.md
          - fig1_continuous_walls11: results/fig1_continuous_walls11/report.md
          - fig1_image_bf16: results/fig1_image_bf16/report.md
          - fig1_image_walls11: results/fig1_image_walls11/report.md
          - fig1_state_entropy025: results/fig1_state_entropy025/report.md
          - fig1_state_walls11: results/fig1_state_walls11/report.md
          - fig1_state_walls_held: results/fig1_state_walls_held/report.md
          - quickstart_precision: results/quickstart_precision/report.md
          - quickstart_walls11: results/quickstart_walls11/report.md
          - quickstart_walls_held: results/quickstart_walls_held/report.md
  - API:
      - vasctk.api: api/api.md
      - Environment: api/env.md
      - Learners: api/algos.md
      - Physics: api/physics.md
      - Phantoms: api/phantoms.md
      - Training: api/train.md
      - Runs: api/runs.md
      - Evaluation and reports: api/evaluation.md
      - Recordings and the robot: api/robot.md
      - Config: api/config.md
      - Command line: api/cli.md
