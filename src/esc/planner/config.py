"""Configuration of the planner node (paper section 4 defaults)."""

from __future__ import annotations

from dataclasses import dataclass

from esc.actions import ACTION_SPACES
from esc.config import param
from esc.frames import check_frame_id
from esc.planner.approach import APPROACHES
from esc.planner.methods import METHODS
from esc.planner.psl import SOLVERS

STACK_DRIVES = ("goal_pose", "navigate_to_pose")  # drive values where another stack drives

@dataclass(frozen=True)
class PlannerConfig:
    """Method, solver, PSL weights and thresholds, and the control loop."""

    goal: str = param("", "Object to find from the start, published latched on /esc/goal for "
                      "the other nodes; empty: wait for a goal on /esc/goal or find_object.")
    method: str = param("esc", "Frontier selection method (docs/extending.md adds one).",
                        choices=METHODS)
    solver: str = param("onehot", "PSL solver (docs/extending.md adds one).", choices=SOLVERS)
    hinge: str = param("linear", "Hinge of the potentials: linear (p=1) or squared (p=2).",
                       choices=("linear", "squared"))
    object_weight: float = param(1.0, "Weight of the two object rules (paper: 1.0).", min=0.0,
                                 max=100.0)
    room_weight: float = param(1.0, "Weight of the two room rules (paper: 1.0).", min=0.0,
                               max=100.0)
    distance_weight: float = param(0.0, "Weight of ShortDist; 0 = the paper's: 1.0, or 2.0 "
                                   "when object and room reasoning are both on.", min=0.0,
                                   max=100.0)
    d_object_m: float = param(1.6, "d_o: an object this close to a frontier is near it.",
                              unit="m", min=0.0, max=20.0)
    d_room_m: float = param(0.6, "d_r: a room cell this close to a frontier is near it.",
                            unit="m", min=0.0, max=20.0)
    d_frontier_m: float = param(1.6, "d_f: frontiers closer than this are not candidates.",
                                unit="m", min=0.0, max=20.0)
    max_steps: int = param(500, "Give up after this many control steps.", min=1, max=100000)
    max_linear_mps: float = param(2.5, "Largest forward speed commanded.", unit="m/s",
                                  min=0.0, max=10.0)
    max_angular_dps: float = param(300.0, "Largest turn rate commanded.", unit="deg/s",
                                   min=0.0, max=3600.0)
    robot_radius_m: float = param(0.18, "Robot radius for planning.", unit="m", min=0.0,
                                  max=1.0)
    inflation_margin_m: float = param(0.05, "Extra clearance kept from obstacles when planning.",
                                      unit="m", min=0.0, max=1.0)
    approach: str = param("view-point", "How a detected goal is approached and when to STOP. "
                          "view-point: the goal hypothesis persists until reached or found "
                          "unreachable; drive to a mapped view point (within "
                          "view_distance_m - stop_margin_m of the instance's mapped extent, "
                          "with a line of sight over the map) and STOP there; an unreachable "
                          "one is dropped and the search goes on. paper-v1: the first rule "
                          "(the best instance of each frame, STOP within goal_stop_radius_m "
                          "of its centre, or near it once goal_budget_steps are spent); kept "
                          "so that committed records stay reproducible.",
                          choices=APPROACHES)
    view_distance_m: float = param(1.0, "view-point: d_s, the success rule's distance: a view "
                                   "point lies within this of the object's footprint and sees "
                                   "it (Habitat ObjectNav's 1.0 m, the paper's section 3.1; "
                                   "esc.sim.metrics).", unit="m", min=0.1, max=5.0)
    stop_margin_m: float = param(0.25, "view-point: STOP this much inside view_distance_m of "
                                 "the mapped extent, room for the error of its mapped position "
                                 "(one 0.25 m forward step).", unit="m", min=0.0, max=2.0)
    hypothesis_switch_margin: float = param(0.1, "view-point: another goal instance takes the "
                                            "target from the one pursued only when its score "
                                            "(its highest detection confidence) is higher by "
                                            "this much.", min=0.0, max=1.0)
    goal_stop_radius_m: float = param(0.5, "paper-v1: STOP within this distance of the "
                                      "detected goal's centre (inside the 1 m of success, "
                                      "with room for the error of its mapped position).",
                                      unit="m", min=0.05, max=3.0)
    stuck_steps: int = param(100, "Drop a target after this many steps without getting 1 m "
                             "from where the robot was.", min=5, max=10000)
    heading_tolerance_deg: float = param(15.0, "Turn in place while the waypoint is more than "
                                         "this far off the heading; within it, drive.",
                                         unit="deg", min=1.0, max=90.0)
    lookahead_m: float = param(0.35, "The waypoint: the lowest-distance cell within this "
                               "radius of the robot.", unit="m", min=0.1, max=3.0)
    frontier_reached_m: float = param(0.4, "A frontier target within this distance is "
                                      "reached (and one with no frontier cell left within it "
                                      "is gone): choose again.", unit="m", min=0.05, max=5.0)
    frontier_budget_min_steps: int = param(60, "Steps a frontier target may take at least "
                                           "before it is dropped and blacklisted.", min=1,
                                           max=10000)
    frontier_budget_factor: float = param(4.0, "... or this many times the steps its path "
                                          "distance needs at 0.25 m per step, if more.",
                                          min=1.0, max=100.0)
    blacklist_radius_m: float = param(0.5, "Frontiers this close to a dropped target are not "
                                      "candidates again.", unit="m", min=0.0, max=5.0)
    progress_radius_m: float = param(1.0, "Getting this far from where the robot was counts "
                                     "as progress (stuck_steps).", unit="m", min=0.1,
                                     max=10.0)
    goal_budget_steps: int = param(150, "Steps the approach to a detected goal may take; then "
                                   "view-point: that hypothesis is dropped and the search goes "
                                   "on; paper-v1: STOP near it.", min=1, max=10000)
    far_goal_distance_m: float = param(3.0, "A goal seen beyond the depth range: drive this "
                                       "far towards its bearing, then look again.", unit="m",
                                       min=0.25, max=20.0)
    far_goal_budget_steps: int = param(30, "Steps a far-goal target may take.", min=1,
                                       max=10000)
    blocked_bumps: int = param(3, "Forward steps in a row that move less than half their "
                               "length before the cell ahead is marked as an obstacle the map "
                               "misses.", min=1, max=100)
    seed: int = param(0, "random-frontier: seed (mixed with the goal name).", min=0,
                      max=2**31 - 1)
    control_period_s: float = param(0.1, "Control period: live mode decides once per period "
                                    "(on the node's clock: simulated time with use_sim_time); "
                                    "commands are each step's motion divided by it (matches "
                                    "the bridge's step_period_s).",
                                    unit="s", min=0.01, max=10.0)
    lockstep: bool = param(False, "Answer every observation exactly once, when its odometry "
                           "and maps of the same stamp are in (with the simulator's lockstep "
                           "mode; reproducible). False: live, one decision per control period "
                           "on the newest maps and pose.")
    action_space: str = param("continuous", "continuous: one Twist per control step on "
                              "/cmd_vel (a turn of up to 30 deg and up to 0.25 m forward "
                              "together; a robot's base); discrete: one of Habitat's actions "
                              "per step on /esc/action (MOVE_FORWARD 0.25 m, TURN_LEFT/RIGHT "
                              "30 deg, STOP; the benchmark's, set by esc eval and by the "
                              "launchers when the simulator runs an episode).",
                              choices=ACTION_SPACES)
    drive: str = param("cmd_vel", "cmd_vel: drive the robot with /cmd_vel; goal_pose: publish "
                       "each target (frontier, then the approach pose by the goal) on "
                       "/esc/frontier for another stack (Nav2) to drive to, and no /cmd_vel; "
                       "navigate_to_pose: send each target to Nav2's NavigateToPose action "
                       "(nav2_action) and act on its result (succeeded: the next decision; "
                       "aborted: that frontier is unreachable; canceled by another client: "
                       "the search ends).",
                       choices=("cmd_vel", "goal_pose", "navigate_to_pose"))
    nav2_action: str = param("navigate_to_pose", "drive navigate_to_pose: the NavigateToPose "
                             "action server (bt_navigator's default name; remap or set for a "
                             "namespaced robot).")
    nav2_behavior_tree: str = param("", "drive navigate_to_pose: the behavior tree file each "
                                    "goal asks for (empty: bt_navigator's default).")
    odom_timeout_s: float = param(0.5, "Live: odometry older than this is stale; the robot "
                                  "holds still until it returns.", unit="s", min=0.05,
                                  max=60.0)
    maps_timeout_s: float = param(5.0, "Live: maps older than this are stale; the robot holds "
                                  "still until they return.", unit="s", min=0.1, max=600.0)
    max_jump_m: float = param(1.0, "A pose jump larger than this between two odometry "
                              "messages restarts the search state (mapping clears its maps "
                              "at the same threshold).", unit="m", min=0.1, max=100.0)
    pose_source: str = param("auto", "Where the robot pose in map_frame comes from. tf: the "
                             "odometry pose moved into map_frame by tf2 (map_frame -> the "
                             "odometry's frame); odom: the odometry pose as it is; auto: tf, "
                             "or odom while no TF has arrived at all (said on /esc/status).",
                             choices=("auto", "tf", "odom"))
    map_frame: str = param("map", "Fixed frame of the maps and of /esc/frontier (REP-105 map).")

    def __post_init__(self) -> None:
        check_frame_id(self.map_frame, "map_frame")
        if self.lockstep and self.drive in STACK_DRIVES:
            raise ValueError(f"drive {self.drive} needs lockstep false: another stack drives, "
                             "nothing answers the simulator's lockstep")
