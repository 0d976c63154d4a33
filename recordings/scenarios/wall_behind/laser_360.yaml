# A 360-degree laser at the base centre, so the local costmap holds the wall behind.
dwatune:
  laser:
    pose:
    - 0.0
    - 0.0
    - 0.0
    range_min: 0.05
    range_max: 10.0
    fov_deg: 360.0
    beams: 720
    rate: 10.0
    frame_id: laser
