// The retarget (retarget.h) and its inputs (constraint_goals.h): every request, result and
// report struct bound as a class with named fields (casters.h); settings as RetargetSettings.
#include <cmath>
#include <limits>
#include <optional>

#include "casters.h"
#include "conversions.h"
#include "mimic/retarget/constraint_goals.h"
#include "mimic/retarget/retarget.h"

namespace mimic::py {
namespace {

void BindRequestTypes(pyb::module_& m) {
  auto box = pyb::class_<OrientedBox>(m, "OrientedBox", "A box (tags.h): centre, rotation, half extents; metres.");
  MIMIC_FIELD(box, OrientedBox, center);
  MIMIC_FIELD(box, OrientedBox, rotation);
  MIMIC_FIELD(box, OrientedBox, half_extents);
  Fields(box);

  pyb::enum_<GoalLocationKind>(m, "GoalLocationKind", "Where an EffectorGoal's location is (goal_plan.h).")
      .value("absolute", GoalLocationKind::kAbsolute)
      .value("relative", GoalLocationKind::kRelative);
  auto goal = pyb::class_<EffectorGoal>(m, "EffectorGoal", "An end-effector goal of the target (goal_plan.h).");
  MIMIC_FIELD(goal, EffectorGoal, effector);
  MIMIC_FIELD(goal, EffectorGoal, effector_offset_ls);
  MIMIC_FIELD(goal, EffectorGoal, frame);
  MIMIC_FIELD(goal, EffectorGoal, hold_start);
  MIMIC_FIELD(goal, EffectorGoal, hold_end);
  MIMIC_FIELD(goal, EffectorGoal, kind);
  MIMIC_FIELD(goal, EffectorGoal, location_ms);
  MIMIC_FIELD(goal, EffectorGoal, relative_joint);
  MIMIC_FIELD(goal, EffectorGoal, relative_offset_ls);
  MIMIC_FIELD(goal, EffectorGoal, keep_orientation);
  MIMIC_FIELD(goal, EffectorGoal, orientation_ms);
  MIMIC_FIELD(goal, EffectorGoal, obstacle);
  MIMIC_FIELD(goal, EffectorGoal, surface_ms);
  Fields(goal);
  goal.def("first", &EffectorGoal::first).def("last", &EffectorGoal::last);

  auto gaze = pyb::class_<GazeGoal>(m, "GazeGoal", "The target looks at point_ms at frame (gaze_solve.h).");
  MIMIC_FIELD(gaze, GazeGoal, frame);
  MIMIC_FIELD(gaze, GazeGoal, point_ms);
  Fields(gaze);

  auto carried =
      pyb::class_<CarriedObject>(m, "CarriedObject", "A MOBILE object the target carries (retarget_report.h).");
  MIMIC_FIELD(carried, CarriedObject, effector);
  MIMIC_FIELD(carried, CarriedObject, grasp_frame);
  MIMIC_FIELD(carried, CarriedObject, release_frame);
  MIMIC_FIELD(carried, CarriedObject, offset_position_ls);
  MIMIC_FIELD(carried, CarriedObject, offset_rotation_ls);
  Fields(carried);

  auto obstacle = pyb::class_<Obstacle>(m, "Obstacle", "A box the hands keep out of (clearance.h).");
  MIMIC_FIELD(obstacle, Obstacle, box_ms);
  MIMIC_FIELD(obstacle, Obstacle, first_frame);
  MIMIC_FIELD(obstacle, Obstacle, last_frame);
  Fields(obstacle);

  auto sight = pyb::class_<LineOfSight>(m, "LineOfSight", "A line of sight in the head joint's frame (gaze.h).");
  MIMIC_FIELD(sight, LineOfSight, head);
  MIMIC_FIELD(sight, LineOfSight, eyes);
  MIMIC_FIELD(sight, LineOfSight, origin_ls);
  MIMIC_FIELD(sight, LineOfSight, forward_ls);
  Fields(sight);

  auto reviewed = pyb::class_<ReviewedConstraint>(m, "ReviewedConstraint",
                                                  "A constraint as reviewed, source joints (constraint_goals.h).");
  MIMIC_FIELD(reviewed, ReviewedConstraint, id);
  MIMIC_FIELD(reviewed, ReviewedConstraint, tag);
  MIMIC_FIELD(reviewed, ReviewedConstraint, frame);
  MIMIC_FIELD(reviewed, ReviewedConstraint, hold_start);
  MIMIC_FIELD(reviewed, ReviewedConstraint, hold_end);
  MIMIC_FIELD(reviewed, ReviewedConstraint, sensor);
  MIMIC_ENUM_FIELD(reviewed, ReviewedConstraint, type, TagTypeName, ParseTagType);
  MIMIC_FIELD(reviewed, ReviewedConstraint, bone);
  MIMIC_FIELD(reviewed, ReviewedConstraint, location);
  MIMIC_ENUM_FIELD(reviewed, ReviewedConstraint, action, ConstraintActionName, ParseConstraintAction);
  MIMIC_FIELD(reviewed, ReviewedConstraint, obstacle);
  MIMIC_FIELD(reviewed, ReviewedConstraint, surface_ms);
  Fields(reviewed);

  auto carry = pyb::class_<SourceCarry>(m, "SourceCarry", "An object the source carries (constraint_goals.h).");
  MIMIC_FIELD(carry, SourceCarry, sensor);
  MIMIC_FIELD(carry, SourceCarry, start);
  MIMIC_FIELD(carry, SourceCarry, end);
  MIMIC_FIELD(carry, SourceCarry, grasp_offset_ls);
  MIMIC_FIELD(carry, SourceCarry, grasp_rotation_ls);
  Fields(carry);
}

void BindResultTypes(pyb::module_& m) {
  auto mapped = pyb::class_<MappedGoals>(m, "MappedGoals", "constraint_goals()'s result (constraint_goals.h).");
  MIMIC_FIELD_RO(mapped, MappedGoals, goals);
  MIMIC_FIELD_RO(mapped, MappedGoals, constraint_of_goal);
  MIMIC_FIELD_RO(mapped, MappedGoals, carried);
  MIMIC_FIELD_RO(mapped, MappedGoals, carry_of);
  MIMIC_FIELD_RO(mapped, MappedGoals, warnings);
  Fields(mapped);

  auto goal = pyb::class_<GoalReport>(m, "GoalReport", "One goal's errors (goal_plan.h).");
  MIMIC_FIELD_RO(goal, GoalReport, error_before_m);
  MIMIC_FIELD_RO(goal, GoalReport, error_after_m);
  MIMIC_FIELD_RO(goal, GoalReport, remaining_m);
  MIMIC_FIELD_RO(goal, GoalReport, reached);
  MIMIC_FIELD_RO(goal, GoalReport, spine_used);
  MIMIC_FIELD_RO(goal, GoalReport, surface_moved_m);
  MIMIC_FIELD_RO(goal, GoalReport, surface_location_ms);
  Fields(goal);

  auto gaze = pyb::class_<GazeReport>(m, "GazeReport", "One gaze goal's errors (gaze_solve.h).");
  MIMIC_FIELD_RO(gaze, GazeReport, error_before_deg);
  MIMIC_FIELD_RO(gaze, GazeReport, error_after_deg);
  Fields(gaze);

  auto track = pyb::class_<CarriedTrack>(m, "CarriedTrack", "A carried object per frame (retarget_report.h).");
  MIMIC_TRACK_FIELD_RO(track, CarriedTrack, positions_ms, 3, FromVec3);
  MIMIC_TRACK_FIELD_RO(track, CarriedTrack, rotations_ms, 4, FromQuat);
  Fields(track);

  auto skate = pyb::class_<FootSkate>(m, "FootSkate", "A foot-skate measure (foot_contacts.h).");
  MIMIC_FIELD_RO(skate, FootSkate, contact_steps);
  MIMIC_FIELD_RO(skate, FootSkate, skating_steps);
  MIMIC_FIELD_RO(skate, FootSkate, ratio);
  MIMIC_FIELD_RO(skate, FootSkate, eval_fps);
  Fields(skate);

  auto feet = pyb::class_<FootReport>(m, "FootReport", "Floor contacts and foot skating (foot_plant.h).");
  MIMIC_FIELD_RO(feet, FootReport, measured);
  MIMIC_FIELD_RO(feet, FootReport, planted);
  MIMIC_FIELD_RO(feet, FootReport, source_floor_m);
  MIMIC_FIELD_RO(feet, FootReport, target_floor_m);
  MIMIC_ARRAY_FIELD_RO(feet, FootReport, contacts);
  MIMIC_FIELD_RO(feet, FootReport, plant_goals);
  MIMIC_FIELD_RO(feet, FootReport, plant_error_m);
  MIMIC_FIELD_RO(feet, FootReport, skate_source);
  MIMIC_FIELD_RO(feet, FootReport, skate_naive);
  MIMIC_FIELD_RO(feet, FootReport, skate_result);
  MIMIC_FIELD_RO(feet, FootReport, skate_source_clip);
  MIMIC_FIELD_RO(feet, FootReport, skate_naive_clip);
  MIMIC_FIELD_RO(feet, FootReport, skate_result_clip);
  MIMIC_FIELD_RO(feet, FootReport, knee_jump_source_rad);
  MIMIC_FIELD_RO(feet, FootReport, knee_jump_naive_rad);
  MIMIC_FIELD_RO(feet, FootReport, knee_jump_result_rad);
  MIMIC_FIELD_RO(feet, FootReport, root_drop_m);
  Fields(feet);

  auto body = pyb::class_<BodyContactReport>(m, "BodyContactReport",
                                             "Hands and knees on the floor, the whole-body shift (body_holds.h).");
  MIMIC_FIELD_RO(body, BodyContactReport, measured);
  MIMIC_ARRAY_FIELD_RO(body, BodyContactReport, contacts);
  MIMIC_FIELD_RO(body, BodyContactReport, goals);
  MIMIC_ARRAY_FIELD_RO(body, BodyContactReport, error_m);
  MIMIC_ARRAY_FIELD_RO(body, BodyContactReport, height_error_m);
  MIMIC_ARRAY_FIELD_RO(body, BodyContactReport, travel_m);
  MIMIC_ARRAY_FIELD_RO(body, BodyContactReport, source_travel_m);
  MIMIC_FIELD_RO(body, BodyContactReport, root_shift_m);
  MIMIC_FIELD_RO(body, BodyContactReport, shifted_frames);
  MIMIC_FIELD_RO(body, BodyContactReport, trunk_turn_rad);
  MIMIC_FIELD_RO(body, BodyContactReport, turned_frames);
  MIMIC_FIELD_RO(body, BodyContactReport, unreachable_frames);
  Fields(body);

  auto clearance = pyb::class_<ClearanceReport>(m, "ClearanceReport", "Hands inside obstacles (clearance.h).");
  MIMIC_FIELD_RO(clearance, ClearanceReport, checked);
  MIMIC_FIELD_RO(clearance, ClearanceReport, frames_inside_before);
  MIMIC_FIELD_RO(clearance, ClearanceReport, frames_inside_after);
  MIMIC_FIELD_RO(clearance, ClearanceReport, depth_before_m);
  MIMIC_FIELD_RO(clearance, ClearanceReport, depth_after_m);
  MIMIC_FIELD_RO(clearance, ClearanceReport, waypoints);
  MIMIC_FIELD_RO(clearance, ClearanceReport, iterations);
  Fields(clearance);

  auto result = pyb::class_<RetargetResult>(m, "RetargetResult", "retarget()'s result (retarget.h).");
  MIMIC_FIELD_RO(result, RetargetResult, motion);
  MIMIC_FIELD_RO(result, RetargetResult, mapped);
  MIMIC_FIELD_RO(result, RetargetResult, goals);
  MIMIC_FIELD_RO(result, RetargetResult, gaze);
  MIMIC_FIELD_RO(result, RetargetResult, carried);
  MIMIC_FIELD_RO(result, RetargetResult, warnings);
  MIMIC_FIELD_RO(result, RetargetResult, feet);
  MIMIC_FIELD_RO(result, RetargetResult, body);
  MIMIC_FIELD_RO(result, RetargetResult, clearance);
  Fields(result);
}

// Settings structs as classes with named fields (defaults from the core); enums as the
// core's names.
void BindRetargetSettings(pyb::module_& m) {
  auto feet = pyb::class_<FootPlantSettings>(m, "FootPlantSettings",
                                             "Planted feet (foot_plant.h); lengths m, times s, speeds m/s.");
  MIMIC_FIELD(feet, FootPlantSettings, enabled);
  MIMIC_UNSET_FIELD(feet, FootPlantSettings, floor_height_m);  // None: the source's lowest sole point
  MIMIC_FIELD(feet, FootPlantSettings, max_extension);
  MIMIC_FIELD(feet, FootPlantSettings, root_ease_s);
  MIMIC_FIELD(feet, FootPlantSettings, max_root_drop_m);
  MIMIC_FIELD(feet, FootPlantSettings, min_segment_s);
  MIMIC_FIELD(feet, FootPlantSettings, release_s);
  MIMIC_FIELD(feet, FootPlantSettings, touch_window_s);
  MIMIC_FIELD(feet, FootPlantSettings, swing_blend_s);
  Fields(feet);
  auto body = pyb::class_<BodyHoldSettings>(
      m, "BodyHoldSettings", "Hands and knees on the floor, holds kept by the whole body (body_holds.h); m, s.");
  MIMIC_FIELD(body, BodyHoldSettings, floor_contacts);
  MIMIC_FIELD(body, BodyHoldSettings, whole_body);
  MIMIC_FIELD(body, BodyHoldSettings, max_extension);
  MIMIC_FIELD(body, BodyHoldSettings, ease_s);
  MIMIC_FIELD(body, BodyHoldSettings, max_shift_m);
  MIMIC_FIELD(body, BodyHoldSettings, knee_tolerance_m);
  Fields(body);
  auto clearance =
      pyb::class_<ClearanceSettings>(m, "ClearanceSettings", "Hands out of the obstacle boxes (clearance.h).");
  MIMIC_FIELD(clearance, ClearanceSettings, enabled);
  MIMIC_FIELD(clearance, ClearanceSettings, margin_m);
  MIMIC_FIELD(clearance, ClearanceSettings, max_iterations);
  Fields(clearance);
  auto transfer = pyb::class_<TransferOptions>(m, "TransferOptions", "The rest-aware rotation transfer (transfer.h).");
  MIMIC_FIELD(transfer, TransferOptions, root_scale);
  MIMIC_FIELD(transfer, TransferOptions, align_rest_directions);
  MIMIC_ENUM_FIELD(transfer, TransferOptions, root_motion, RootMotionName, ParseRootMotion);
  MIMIC_UNSET_FIELD(transfer, TransferOptions, floor_m);  // None: the source's lowest sole point
  Fields(transfer);
  auto retarget = pyb::class_<RetargetSettings>(m, "RetargetSettings", "What a retarget may change (retarget.h).");
  MIMIC_ENUM_FIELD(retarget, RetargetSettings, mode, InterpolationModeName, ParseInterpolationMode);
  MIMIC_FIELD(retarget, RetargetSettings, transfer);
  MIMIC_FIELD(retarget, RetargetSettings, spine_assist);
  MIMIC_FIELD(retarget, RetargetSettings, spine_limit_rad);
  MIMIC_FIELD(retarget, RetargetSettings, clavicle_limit_rad);
  MIMIC_FIELD(retarget, RetargetSettings, reach_tolerance_m);
  MIMIC_FIELD(retarget, RetargetSettings, neck_share);
  MIMIC_FIELD(retarget, RetargetSettings, keep_mapped);  // false: the result's mapped stays empty
  MIMIC_FIELD(retarget, RetargetSettings, feet);
  MIMIC_FIELD(retarget, RetargetSettings, body);
  MIMIC_FIELD(retarget, RetargetSettings, clearance);
  Fields(retarget);
}
}  // namespace

void BindRetarget(pyb::module_& m) {
  BindRequestTypes(m);
  BindResultTypes(m);
  BindRetargetSettings(m);
  // The core's names of the report's indexed points (FootReport.contacts, BodyContactReport's arrays).
  std::vector<std::string> body_points;
  for (int k = 0; k < kBodyPointCount; ++k) body_points.push_back(BodyPointName(k));
  m.attr("BODY_POINT_NAMES") = body_points;
  // FootReport.contacts is indexed [2 * side + (0 heel | 1 toe)], side 0 left (foot_plant.h).
  m.attr("FOOT_POINT_NAMES") = std::vector<std::string>{"left_heel", "left_toe", "right_heel", "right_toe"};

  m.def(
      "constraint_goals",
      [](const Skeleton& src, const Motion& motion, const Skeleton& tgt, const pyb::object& src_map,
         const pyb::object& tgt_map, const std::vector<ReviewedConstraint>& constraints,
         const std::vector<SourceCarry>& carries) {
        const BoneMap sm = MapOrDetect(src, src_map, "source"), tm = MapOrDetect(tgt, tgt_map, "target");
        MappedGoals mapped;
        Check(MapConstraintsToGoals(src, motion, sm, tgt, tm, constraints, carries, &mapped));
        return mapped;
      },
      pyb::arg("source"), pyb::arg("source_motion"), pyb::arg("target"), pyb::kw_only(),
      pyb::arg("source_map") = pyb::none(), pyb::arg("target_map") = pyb::none(),
      pyb::arg("constraints") = std::vector<ReviewedConstraint>(), pyb::arg("carries") = std::vector<SourceCarry>(),
      "Reviewed constraints and source carries as the target's goals and carried objects (constraint_goals.h). "
      "Maps: {role: joint} or None (detect).");

  m.def(
      "retarget",
      [](const Skeleton& src, const Motion& motion, const Skeleton& tgt, const pyb::object& src_map,
         const pyb::object& tgt_map, std::vector<EffectorGoal> goals, std::vector<GazeGoal> gaze,
         std::vector<CarriedObject> carried, std::vector<Obstacle> obstacles,
         const std::optional<LineOfSight>& line_of_sight, const std::optional<RetargetSettings>& settings_arg) {
        RetargetRequest req;
        req.source = &src;
        req.source_motion = &motion;
        req.target = &tgt;
        req.source_map = MapOrDetect(src, src_map, "source");
        req.target_map = MapOrDetect(tgt, tgt_map, "target");
        req.goals = std::move(goals);
        req.gaze = std::move(gaze);
        req.carried = std::move(carried);
        req.obstacles = std::move(obstacles);
        if (line_of_sight) req.line_of_sight = *line_of_sight;
        const RetargetSettings settings = settings_arg.value_or(RetargetSettings());
        RetargetResult res;
        Status st;
        {
          pyb::gil_scoped_release release;
          st = Retarget(req, settings, &res);
        }
        Check(st);
        return res;
      },
      pyb::arg("source"), pyb::arg("source_motion"), pyb::arg("target"), pyb::kw_only(),
      pyb::arg("source_map") = pyb::none(), pyb::arg("target_map") = pyb::none(),
      pyb::arg("goals") = std::vector<EffectorGoal>(), pyb::arg("gaze") = std::vector<GazeGoal>(),
      pyb::arg("carried") = std::vector<CarriedObject>(), pyb::arg("obstacles") = std::vector<Obstacle>(),
      pyb::arg("line_of_sight") = pyb::none(), pyb::arg("settings") = pyb::none(),
      "Map a clip onto the target keeping its goals (retarget.h). Maps: {role: joint} or None (detect); "
      "line_of_sight None derives the target's; settings None: RetargetSettings' defaults.");
}

}  // namespace mimic::py
