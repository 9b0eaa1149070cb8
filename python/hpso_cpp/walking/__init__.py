"""Walking validation of planned paths: a step-based humanoid gait, a path follower and trials.

The gait layer (:mod:`hpso_cpp.walking.gait`) and the path follower
(:mod:`hpso_cpp.walking.follower`) are pure numpy. The world (:mod:`~hpso_cpp.walking.world`),
the body (:mod:`~hpso_cpp.walking.humanoid`), trials (:mod:`~hpso_cpp.walking.trial`), batches
(:mod:`~hpso_cpp.walking.batch`) and pictures (:mod:`~hpso_cpp.walking.render`) need PyBullet
(the ``sim`` extra), imported only when a world is built.

The validator is kinematic: the humanoid is posed along the executed steps at every tick and
checked for contacts with the obstacles; it is not simulated physically, so balance is not
checked (falls are drawn by the gait model).
"""

from hpso_cpp.walking.batch import BatchResult, Validation, run_batch, validate_plan
from hpso_cpp.walking.camera import CameraConfig, CameraPose, Frame, HeadCamera
from hpso_cpp.walking.follower import (
    LOCALISATION_MODES,
    FollowerConfig,
    PathFollower,
    WalkResult,
    default_overshoot,
    iter_steps,
    start_pose,
    walk,
    walk_steps,
)
from hpso_cpp.walking.gait import (
    GAIT_PRESETS,
    DeadReckoning,
    Gait,
    GaitLimits,
    GaitPreset,
    Pose2D,
    StepCommand,
    StepOutcome,
    gait_preset,
)
from hpso_cpp.walking.ground_map import UNSEEN_POLICIES, GroundMap
from hpso_cpp.walking.humanoid import (
    BODY_HEIGHTS,
    BodyTrajectory,
    Humanoid,
    WalkCycle,
    body_trajectory,
    load_walk_cycle,
)
from hpso_cpp.walking.loop import LoopConfig, PlanEvent, VisionTrialResult, run_loop_trial
from hpso_cpp.walking.perception import Observation, PerceptionConfig, perceive
from hpso_cpp.walking.render import CAMERAS, render_frame, render_trial, write_gif
from hpso_cpp.walking.trial import (
    MIN_TICK_HZ,
    TIME_LIMIT,
    Contact,
    TrialMotion,
    TrialResult,
    WalkingSession,
    check_walk,
    motion_from_walk,
    paths_to_field,
    run_trial,
    trial_motion,
)
from hpso_cpp.walking.vision_batch import (
    SideBySide,
    VisionBatchResult,
    compare_validation,
    run_vision_batch,
)
from hpso_cpp.walking.world import OBSTACLE_HEIGHTS, FieldWorld, ObstacleBody, field_to_world

__all__ = [
    "BODY_HEIGHTS",
    "CAMERAS",
    "GAIT_PRESETS",
    "LOCALISATION_MODES",
    "MIN_TICK_HZ",
    "OBSTACLE_HEIGHTS",
    "TIME_LIMIT",
    "UNSEEN_POLICIES",
    "BatchResult",
    "BodyTrajectory",
    "CameraConfig",
    "CameraPose",
    "Contact",
    "DeadReckoning",
    "FieldWorld",
    "FollowerConfig",
    "Frame",
    "Gait",
    "GaitLimits",
    "GaitPreset",
    "GroundMap",
    "HeadCamera",
    "Humanoid",
    "ObstacleBody",
    "Observation",
    "PerceptionConfig",
    "PathFollower",
    "Pose2D",
    "StepCommand",
    "StepOutcome",
    "TrialMotion",
    "TrialResult",
    "Validation",
    "VisionBatchResult",
    "SideBySide",
    "VisionTrialResult",
    "PlanEvent",
    "LoopConfig",
    "WalkCycle",
    "WalkResult",
    "WalkingSession",
    "body_trajectory",
    "default_overshoot",
    "field_to_world",
    "gait_preset",
    "iter_steps",
    "load_walk_cycle",
    "paths_to_field",
    "perceive",
    "render_frame",
    "render_trial",
    "run_batch",
    "run_trial",
    "validate_plan",
    "start_pose",
    "trial_motion",
    "walk",
    "walk_steps",
    "write_gif",
    "motion_from_walk",
    "check_walk",
    "compare_validation",
    "run_vision_batch",
    "run_loop_trial",
]
