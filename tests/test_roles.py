import pytest

from dwatune.errors import RecordingError
from dwatune.recording.roles import assign_roles
from dwatune.recording.source import TopicMeta


def make(pairs, undecodable=()):
    return {n: TopicMeta(n, t, 10, n not in undecodable, None) for n, t in pairs}


ODOM, SCAN, PATH = "nav_msgs/msg/Odometry", "sensor_msgs/msg/LaserScan", "nav_msgs/msg/Path"
TWIST, TWS = "geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"
GRID, POSE, TF = (
    "nav_msgs/msg/OccupancyGrid",
    "geometry_msgs/msg/PoseStamped",
    "tf2_msgs/msg/TFMessage",
)


def test_move_base_recording_roles():
    roles = assign_roles(
        make(
            [
                ("/odom", ODOM),
                ("/odometry/filtered", ODOM),
                ("/scan", SCAN),
                ("/move_base/NavfnROS/plan", PATH),
                ("/move_base/TrajectoryPlannerROS/local_plan", PATH),
                ("/cmd_vel", TWIST),
                ("/teleop/cmd_vel", TWIST),
                ("/move_base/local_costmap/costmap", GRID),
                ("/move_base/global_costmap/costmap", GRID),
                ("/map", GRID),
                ("/move_base_simple/goal", POSE),
                ("/amcl_pose_stamped", POSE),
                ("/tf", TF),
                ("/tf_static", TF),
            ]
        )
    )
    assert roles.odom == "/odom"
    assert roles.scans == ("/scan",)
    assert roles.plan == "/move_base/NavfnROS/plan"
    assert roles.cmd == "/cmd_vel"
    assert roles.costmap == "/move_base/local_costmap/costmap"
    assert roles.map == "/map"
    assert roles.goal == "/move_base_simple/goal"
    assert (roles.tf, roles.tf_static) == ("/tf", "/tf_static")
    assert not roles.by_type_only


def test_local_plan_is_never_the_global_plan_and_pose_is_not_a_goal():
    roles = assign_roles(make([("/local_plan", PATH), ("/location", POSE), ("/velocity", TWS)]))
    assert roles.plan is None
    assert roles.goal is None
    assert roles.cmd == "/velocity"
    assert roles.by_type_only == {"cmd"}


def test_several_scanners_and_derived_scans():
    roles = assign_roles(
        make([("/front/scan", SCAN), ("/rear/scan", SCAN), ("/stable_scan", SCAN)])
    )
    assert roles.scans == ("/front/scan", "/rear/scan")
    assert assign_roles(make([("/scan", SCAN), ("/stable_scan", SCAN)])).scans == ("/scan",)
    assert assign_roles(make([("/hokuyo", SCAN)])).scans == ("/hokuyo",)


def test_undecodable_topics_are_not_chosen():
    roles = assign_roles(make([("/odom", ODOM), ("/wheel_odom", ODOM)], undecodable={"/odom"}))
    assert roles.odom == "/wheel_odom"


def test_overrides_win_and_are_checked():
    t = make([("/odom", ODOM), ("/odom2", ODOM), ("/scan", SCAN), ("/cmd_vel", TWIST)])
    roles = assign_roles(t, {"odom": "odom2", "scans": ["/scan"]})
    assert roles.odom == "/odom2"
    with pytest.raises(RecordingError, match=r"no topic /odm for --odom-topic; did you mean"):
        assign_roles(t, {"odom": "/odm"})
    with pytest.raises(RecordingError, match=r"/cmd_vel is geometry_msgs/msg/Twist, but the scans"):
        assign_roles(t, {"scans": ["/cmd_vel"]})
