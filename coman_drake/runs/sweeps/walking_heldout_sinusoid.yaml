# The HELD-OUT family of walking cases of walking_train_sinusoid.yaml: the same distributions,
# drawn from other seeds (1000-1007). Fixed before any walking parameter was chosen and never
# changed since; results are reported on it, nothing is chosen on it.
extends: walking_train_sinusoid.yaml
name: walking_heldout_sinusoid
seed: 1000
