# The documentation site: `make docs` (built in CI by tests/test_docs.py, warnings as errors)
site_name: vasctk
site_description: RL for robot-assisted guidewire delivery, in simulation, on replays and on robots
repo_url: https://github.com/vasctk/vasctk
docs_dir: docs
site_dir: outputs/site
strict: true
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
      - Wire physics: physics.md
      - The real robot: robot.md
      - What is guarded: guarded.md
  - Results:
      - Overview: results/README.md
      - Learning that works: results/learning.md
      - paper_fig5: results/paper_fig5/report.md
      - paper_fig5 on the session-11 walls (session 14): results/paper_fig5_walls11/report.md
      - paper_fig7a: results/paper_fig7a/report.md
      - paper_fig7a on the session-11 walls (session 14): results/paper_fig7a_walls11/report.md
      - paper_fig7b: results/paper_fig7b/report.md
      - paper_fig8: results/paper_fig8/report.md
      - fig1_image: results/fig1_image/report.md
      - fig1_image on the session-11 walls: results/fig1_image_walls11/report.md
      - fig1_state: results/fig1_state/report.md
      - fig1_state on the session-11 walls: results/fig1_state_walls11/report.md
      - fig1_state at target entropy 0.25 ln 10 (session 14): results/fig1_state_entropy025/report.md
      - fig1_continuous: results/fig1_continuous/report.md
      - fig1_continuous on the session-11 walls: results/fig1_continuous_walls11/report.md
      - fig1_continuous at lr 3e-4: results/fig1_continuous_lr3e-4/report.md
      - fig1_continuous with the unsafe-end penalty: results/fig1_continuous_safe/report.md
      - fork_state: results/fork_state/report.md
      - quickstart: results/quickstart/report.md
      - quickstart on the session-11 walls: results/quickstart_walls11/report.md
      - Superseded (paper_fig5, sessions 2-3): results/superseded/paper_fig5_cpu/report.md
      - Superseded (paper_fig7b, sessions 2-3): results/superseded/paper_fig7b_cpu/report.md
      - Superseded (paper_fig8 pilot, session 8): results/superseded/paper_fig8_pilot/report.md
  - API:
      - vasctk.api: api/api.md
      - Environment: api/env.md
      - Learners: api/algos.md
      - Physics: api/physics.md
      - Phantoms: api/phantoms.md
      - Runs: api/runs.md
      - Evaluation and reports: api/evaluation.md
      - Recordings and the robot: api/robot.md
      - Config: api/config.md
