site_name: coman_drake
site_description: >-
  The compliant humanoid COMAN balancing on a changing slope (Li, Zhou, Tsagarakis, Caldwell,
  Autonomous Robots 40(6), 2016) as a runnable Drake systems diagram.
docs_dir: docs

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      toggle:
        icon: material/brightness-7
        name: Switch to dark mode
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      toggle:
        icon: material/brightness-4
        name: Switch to light mode

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - attr_list
  - md_in_html
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      base_path: [docs, .]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_missing_types: false
              returns_multiple_items: false
              returns_named_value: false
            show_source: false
            show_root_heading: true
            members_order: source

# The tables under generated/ are written from runs and included into the pages with
# snippets; they are not pages of their own.
exclude_docs: |
  /generate.py
  /generate_stabilizers.py
  /generate_robots.py

not_in_nav: |
  /generated/

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The model: model.md
  - The controller (Fig. 7):
      - controller/index.md
      - Terrain estimator: controller/terrain-estimator.md
      - Admittance controller: controller/admittance-controller.md
      - Attitude compensation: controller/attitude-compensation.md
      - COM inverse kinematics: controller/com-inverse-kinematics.md
      - Series-elastic actuators: controller/series-elastic-actuators.md
      - Walking pattern: controller/walking-pattern.md
  - Experiments:
      - experiments/index.md
      - "Exp. I: estimation under pushes": experiments/exp1.md
      - "Exp. II: push and release": experiments/exp2.md
      - "Exp. III: pendulum impact": experiments/exp3.md
      - "Exp. IV: the tilting platform": experiments/exp4.md
      - "Exp. V: walking in place": experiments/exp5.md
  - Extensions:
      - extensions/index.md
      - Sag compensation: extensions/sag-compensation.md
      - IMU latency compensation: extensions/imu-latency-compensation.md
      - Stance anchor: extensions/stance-anchor.md
      - COM filter: extensions/com-filter.md
      - Swing-sole levelling: extensions/swing-levelling.md
      - Torso IMU feedback: extensions/torso-feedback.md
      - One-foot support authority: extensions/support-authority.md
      - Tracking filter: extensions/tracking-filter.md
      - Fresh feet: extensions/fresh-feet.md
      - Double-support roll probe: extensions/roll-probe.md
      - Edge pitch: extensions/edge-pitch.md
      - Stopping step: extensions/stopping-step.md
  - Guides:
      - Configuration: configuration.md
      - Stabilisers, your own: stabilizers.md
      - Two stabilisers compared: stabilizers-compared.md
      - Two robots compared: robots-compared.md
      - Sweeps: sweeps.md
      - The COMTEST bench: comtest.md
      - Sensing and faults: sensing.md
      - Walking on slopes: walking.md
      - Linearised stability: stability.md
      - Speed: speed.md
  - Decisions:
      - decisions/index.md
      - Adopted:
          - decisions/0001-measured-discretisation.md
          - decisions/0002-rate-filter-2hz.md
          - decisions/0003-support-frame-estimate.md
          - decisions/0004-eq17-hold.md
          - decisions/0005-eq23-reading.md
          - decisions/0006-exp3-release-18deg.md
          - decisions/0007-lower-body-model.md
          - decisions/0008-servo-gain-split.md
          - decisions/0009-com-filter-3hz.md
          - decisions/0010-exp2-push-5cm.md
          - decisions/0011-exp1-holding-hand.md
          - decisions/0012-exp4-frequency.md
          - decisions/0013-walking-pattern.md
          - decisions/0014-training-and-heldout-families.md
          - decisions/0015-phase-averaged-grf-measure.md
          - decisions/0016-sag-compensation.md
          - decisions/0017-imu-latency-compensation.md
          - decisions/0018-coman-sensing-preset.md
          - decisions/0019-stance-anchor.md
          - decisions/0020-fresh-feet.md
          - decisions/0021-equilibrium-rate-filter.md
          - decisions/0022-matched-equilibrium-filter.md
          - decisions/0023-swing-sole-levelling.md
          - decisions/0024-stopping-step.md
          - decisions/0025-roll-probe.md
          - decisions/0026-edge-pitch.md
          - decisions/0027-tracking-filter.md
          - decisions/0028-support-authority-per-axis.md
          - decisions/0029-torso-feedback-pitch.md
          - decisions/0030-extensions-apart.md
          - decisions/0031-comtest-speeds.md
          - decisions/0032-dcm-gains.md
          - decisions/0033-whole-body-servo-gains.md
          - decisions/0034-default-robot-model.md
      - Rejected:
          - decisions/0040-rejected-edge-hold.md
          - decisions/0041-rejected-per-axis-bands.md
          - decisions/0042-rejected-one-foot-stiffness-schedule.md
          - decisions/0043-rejected-scalar-authority.md
          - decisions/0044-rejected-authority-first-identification.md
          - decisions/0045-rejected-swing-sole-position.md
          - decisions/0046-rejected-deeper-landing.md
          - decisions/0047-rejected-roll-gain.md
          - decisions/0048-rejected-com-filter-candidates.md
          - decisions/0049-rejected-stop-settle-and-brake.md
          - decisions/0050-rejected-levelling-release-variants.md
          - decisions/0051-rejected-landing-edge-remedies.md
          - decisions/0052-rejected-equilibrium-lead.md
          - decisions/0053-rejected-walking-rate-filter-2hz.md
          - decisions/0054-rejected-support-frame-alternatives.md
          - decisions/0055-rejected-sea-linear-system.md
  - API reference:
      - api/index.md
      - The robot and its lab:
          - Model: api/robot-model.md
          - Platform: api/robot-platform.md
          - Sensors: api/robot-sensors.md
          - Compiled kinematics: api/robot-kinematics-kernel.md
          - Sensing and faults: api/robot-sensor-faults.md
          - Series-elastic actuators: api/robot-series-elastic-actuators.md
          - Disturbances: api/robot-disturbances.md
          - Sway angle: api/robot-sway.md
      - The paper's blocks:
          - Terrain estimator: api/terrain-estimator.md
          - Admittance controller: api/admittance-controller.md
          - Admittance law: api/admittance-law.md
          - Attitude compensation: api/attitude-compensation.md
          - COM inverse kinematics: api/com-inverse-kinematics.md
          - Walking pattern: api/walking-pattern.md
          - Low-pass filter: api/filters.md
      - Extensions:
          - Registry and presets: api/extensions.md
          - Extension interface: api/extension-base.md
          - Sag compensation: api/ext-sag-compensation.md
          - IMU latency compensation: api/ext-imu-latency.md
          - Stance anchor: api/ext-stance-anchor.md
          - COM filter: api/ext-com-filter.md
          - Swing-sole levelling: api/ext-swing-levelling.md
          - Torso IMU feedback: api/ext-torso-feedback.md
          - One-foot authority: api/ext-support-authority.md
          - Tracking filter: api/ext-tracking-filter.md
          - Fresh feet: api/ext-fresh-feet.md
          - Roll probe and edge pitch: api/ext-roll-probe.md
          - Stopping step: api/ext-stopping-step.md
      - Stabilisers, scenarios, builders:
          - Stabiliser kinds: api/controllers.md
          - Stabiliser interface: api/controllers-interface.md
          - "DCM stabiliser: estimator": api/controllers-dcm-estimator.md
          - "DCM stabiliser: feedback": api/controllers-dcm-feedback.md
          - "DCM stabiliser: wrench distribution": api/controllers-dcm-distribution.md
          - "DCM stabiliser: foot control": api/controllers-dcm-foot-control.md
          - "DCM stabiliser: targets": api/controllers-dcm-targets.md
          - "DCM stabiliser: the kind": api/controllers-dcm-kind.md
          - The paper's stabiliser: api/controllers-paper.md
          - The loop under construction: api/controllers-loop.md
          - Scenario: api/scenario.md
          - Builders: api/diagram.md
      - Runs and analysis:
          - Experiments: api/runs-experiments.md
          - Metrics: api/runs-metrics.md
          - Walking metrics: api/runs-walking-metrics.md
          - Sweeps: api/runs-sweep.md
          - Envelopes: api/runs-envelope.md
          - Fault suite: api/runs-faults.md
          - Walking families: api/runs-walking-family.md
          - Identification: api/runs-sysid.md
          - Row schema: api/runs-row-schema.md
          - Analysis: api/analysis.md
          - Sway frequency response: api/analysis-sway-response.md
      - The COMTEST bench:
          - Bench driver: api/bench-comtest.md
          - Indicators: api/comtest-indicators.md
  - Changelog: changelog.md
