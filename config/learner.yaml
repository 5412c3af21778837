# Parameters of the learner node (defaults; every one is declared in snet_ros/nodes/learner_node.py).
# Use: ros2 run snet_ros learner --ros-args --params-file config/learner.yaml
learner:
  ros__parameters:
    # checkpoint file (atomic npz), resumed at start; '' disables checkpoints
    model_path: 'snet_model.npz'
    # most triplets kept for training (oldest dropped)
    buffer_size: 5000
    # retrain after this many new triplets
    train_every: 200
    # no automatic training below this many buffered triplets
    min_triplets: 100
    # receptive fields of the SNet
    n_sensors: 9
    # movement fields of the SNet
    n_motors: 9
    # size the model for at least this many action ids
    n_actions_min: 0
    # SNet outer iterations per training
    max_iter: 200
    # SNet early-stopping patience
    patience: 10
    # wall-time cap of one training, seconds
    time_budget_s: 60.0
    # share of the buffer held out for early stopping
    val_fraction: 0.2
    # seed of the SNet initialisation and the validation split
    seed: 0
    # update rate of the self-caused residual level
    exafference_alpha: 0.05
    # frames scoring above this do not update the level
    exafference_threshold: 3.0
    # pixels per retina pixel in snet/rf_map
    map_scale: 16
    # period of snet/status
    status_period_s: 2.0
