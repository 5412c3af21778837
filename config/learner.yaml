# Parameters of the learner node (defaults; every one is declared in snet_ros/nodes/learner_node.py).
# Use: ros2 run snet_ros learner --ros-args --params-file config/learner.yaml
# mode: 'batch' retrains an SNet on the buffer every train_every triplets (in a worker process);
# 'online' updates an OnlineSNet from every triplet (forgetting, online_* and checkpoint_every).
learner:
  ros__parameters:
    # batch: retrain SNet every train_every triplets; online: update an OnlineSNet from every triplet
    mode: 'batch'
    # checkpoint file (atomic npz), resumed at start; '': $ROS_HOME/snet_ros/snet_model.npz; 'none': no checkpoints
    model_path: ''
    # the collector's quantiser file, read to lay snet/mf_map out over the motion axes; '': $ROS_HOME/snet_ros/quantiser.npz; 'none': id order
    quantiser_path: ''
    # most triplets kept for training (oldest dropped); online: the replay buffer
    buffer_size: 5000
    # batch: retrain after this many new triplets
    train_every: 200
    # batch: no automatic training below this many buffered triplets
    min_triplets: 100
    # receptive fields of the SNet
    n_sensors: 9
    # movement fields of the SNet
    n_motors: 9
    # batch: forward-model forms fitted at each training; the lowest validation RMSE is kept
    forms: paper residual local
    # size the model for at least this many action ids
    n_actions_min: 0
    # batch: SNet outer iterations per training
    max_iter: 200
    # batch: SNet early-stopping patience
    patience: 10
    # batch: plateau stopping tolerance (SNet); 0.0: patience only
    plateau_tol: 5.0e-05
    # batch: wall-time cap of one training, seconds
    time_budget_s: 60.0
    # batch: share of the buffer held out (time blocks) to stop early and choose the form
    val_fraction: 0.2
    # seed of the SNet initialisation and the validation split
    seed: 0
    # online: forgetting factor per triplet, in (0, 1] (1 / (1 - f) triplets of memory)
    forgetting: 0.999
    # online: buffered triplets before the model is updated (and, from scratch, used)
    online_warmup: 200
    # online: triplets between receptive-field (S) steps
    online_s_every: 50
    # online: L-BFGS-B iterations per S step
    online_s_steps: 10
    # online: triplets between idle-time refine rounds (joint steps on the buffer in the worker; 0: none)
    online_refine_every: 0
    # online: most triplets waiting for the worker (oldest dropped)
    max_pending: 200
    # online: checkpoint after this many updated triplets
    checkpoint_every: 200
    # update rate of the self-caused residual level
    exafference_alpha: 0.05
    # frames scoring above this do not update the level
    exafference_threshold: 3.0
    # pixels per retina pixel in snet/rf_map
    map_scale: 16
    # period of snet/status
    status_period_s: 2.0
