# Parameters of the collector node (defaults; every one is declared in snet_ros/nodes/collector_node.py).
# Use: ros2 run snet_ros collector --ros-args --params-file config/collector.yaml
collector:
  ros__parameters:
    # raw: sensor_msgs/Image on camera/image_raw; compressed: sensor_msgs/CompressedImage on camera/image_raw/compressed
    image_transport: 'raw'
    # read poses from this MAVLink stream (e.g. 'udpin:127.0.0.1:14550') instead of the odom topic; '' uses odom
    mavlink_url: ''
    # MAVLink pose times: 'receipt' (time_boot_ms mapped to this node's clock at the first message) or 'boot' (time_boot_ms + mavlink_time_offset_s)
    mavlink_time_base: 'receipt'
    # seconds added to time_boot_ms with mavlink_time_base 'boot'
    mavlink_time_offset_s: 0.0
    # time between the two frames of a triplet, seconds
    dt_s: 0.5
    # slack for stamp jitter, as a fraction of dt_s
    tolerance_fraction: 0.02
    # a frame later than this many dt_s restarts the pairing
    max_gap_factor: 2.0
    # retina rows (rows x columns <= 4096)
    retina_height: 15
    # retina columns
    retina_width: 15
    # resize of the frame to the retina: area or bilinear
    interpolation: 'area'
    # frame of (dx, dy): 'body' (heading frame: what a body-fixed camera sees) or 'world'
    frame: 'body'
    # k-means bins per motion axis (dx, dy, dz, dyaw)
    n_bins: 4
    # pairs used to fit the quantiser before triplets flow
    warmup: 100
    # bin combinations unseen in warm-up: 'new' (new action id) or 'ignore' (drop the triplet)
    unknown: 'new'
    # poses further apart are not interpolated between
    max_pose_gap_s: 0.5
    # save the fitted quantiser here (atomic npz) and load it on start; '': $ROS_HOME/snet_ros/quantiser.npz; 'none': in memory only
    quantiser_path: ''
    # seed of the k-means initialisation
    seed: 0
    # frame_id of the triplets; '' uses the images' frame_id
    camera_frame_id: ''
    # period of snet/collector_status
    status_period_s: 2.0
