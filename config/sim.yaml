# Parameters of the sim node (defaults; every one is declared in snet_ros/nodes/sim_node.py).
# Use: ros2 run snet_ros sim --ros-args --params-file config/sim.yaml
sim:
  ros__parameters:
    # built-in environment (texture, vstripes, dstripes, dots, gravel, grass, brick) or an
    # image file path; may change at run time
    environment: 'texture'
    # side of a built-in environment in pixels
    env_size: 512
    # seed of the environment, start point and flight
    seed: 0
    # camera image width in pixels
    camera_width: 64
    # camera image height in pixels
    camera_height: 64
    # down (looking straight down) or forward (a pitched pinhole over a textured ground, a
    # treeline and sky)
    camera_mode: 'down'
    # forward mode: downward pitch of the camera, degrees
    forward_pitch_deg: 10.0
    # forward mode: horizontal field of view, degrees
    forward_hfov_deg: 80.0
    # frames per second of wall time
    camera_rate_hz: 10.0
    # flight seconds per wall second
    time_scale: 1.0
    # image encoding: mono8, rgb8, bgr8, mono16, 32FC1
    encoding: 'mono8'
    # also publish camera/image_raw/compressed (PNG)
    publish_compressed: false
    # flight protocol: xy (translations), rz (yaw and altitude), random (continuous)
    flight: 'random'
    # flight seconds per move (between velocity changes)
    move_period_s: 0.5
    # largest x/y move per period, in environment pixels
    max_step_px: 8.0
    # largest yaw change per period, radians
    max_dyaw: 0.3
    # largest altitude change per period, metres
    max_dz: 0.5
    # step values per axis for the xy and rz flights
    n_levels: 4
    # size of one environment pixel on the ground, metres
    metres_per_pixel: 0.01
    # altitude (m) at which zoom = 1; zoom = altitude_ref / z
    altitude_ref: 10.0
    # lowest altitude of the flight, metres
    z_min: 7.0
    # highest altitude of the flight, metres
    z_max: 14.0
    # world frame of the odometry (REP 105)
    frame_id: 'odom'
    # body frame of the odometry
    child_frame_id: 'base_link'
    # frame_id of the camera images
    camera_frame_id: 'camera'
    # draw the external moving object (exafference tests)
    object_enabled: false
    # flight time at which the object schedule starts, seconds
    object_start_s: 0.0
    # seconds visible in each on/off cycle
    object_on_s: 3.0
    # seconds hidden in each on/off cycle
    object_off_s: 3.0
    # side of the object square, camera pixels
    object_size_px: 16
    # object speed over the image, camera pixels per second
    object_speed_px_s: 20.0
    # object intensity in [0, 1]
    object_value: 1.0
