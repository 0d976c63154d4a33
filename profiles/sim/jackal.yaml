# BARN's Clearpath Jackal for `dwatune simulate`: only the `dwatune:` block (what move_base files
# do not say). Use it after the move_base files, e.g. the BARN benchmark's params/*.yaml.
#
# Where the values come from: the BARN challenge's Jackal (Daffan/the-barn-challenge): a
# differential base with a 270-degree, 720-beam, 30 m laser at the base centre. The base's
# acceleration limits are not set, so the planner's acc_lim_x / acc_lim_theta apply.
dwatune:
  kinematics: differential
  laser:
    pose: [0.0, 0.0, 0.0]
    range_min: 0.1
    range_max: 30.0
    fov_deg: 270.0
    beams: 720
    rate: 10.0
    frame_id: front_laser
