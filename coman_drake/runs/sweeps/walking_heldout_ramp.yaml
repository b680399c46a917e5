# The HELD-OUT family of walking cases of walking_train_ramp.yaml: the same distributions,
# drawn from other seeds (1000-1007). Fixed before any walking parameter was chosen and never
# changed since; results are reported on it, nothing is chosen on it.
extends: walking_train_ramp.yaml
name: walking_heldout_ramp
seed: 1000
