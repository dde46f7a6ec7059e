// Abstraction (paper §3, §4, §6): signals, zero-crossings, tags, constraints, gaze.
//
// Sensors, tags and settings come in as plain dicts (keys documented on `abstract`); results go
// out as dicts of numpy arrays / lists of dicts. Quaternions are (w, x, y, z), converted only
// through conversions.h. Lengths in metres, world Z up, frames 0-based.
#include <pybind11/stl.h>

#include <optional>
#include <set>
#include <string>

#include "casters.h"
#include "conversions.h"
#include "mimic/abstraction/abstraction.h"
#include "mimic/abstraction/gaze.h"
#include "mimic/abstraction/tags.h"
#include "mimic/abstraction/zero_crossings.h"
#include "mimic/base/signal.h"

namespace mimic::py {
namespace {

Array FromVec(const Eigen::Vector3d& v) {
  Array a = NewArray({3});
  double* p = a.mutable_data();
  p[0] = v.x();
  p[1] = v.y();
  p[2] = v.z();
  return a;
}

Array FromQ(const Eigen::Quaterniond& q) {
  Array a = NewArray({4});
  FromQuat({q}, a.mutable_data());
  return a;
}

// Settings structs as classes with named fields (casters.h), defaults from the core.
void BindAbstractionSettings(pyb::module_& m) {
  auto sensor =
      pyb::class_<Sensor>(m, "Sensor", "A tracked point: a joint's head plus an offset in its frame (tags.h).");
  MIMIC_FIELD(sensor, Sensor, name);
  MIMIC_FIELD(sensor, Sensor, joint);
  MIMIC_FIELD(sensor, Sensor, offset_ls);
  Fields(sensor);
  auto tag =
      pyb::class_<TagSite>(m, "TagSite", "A tagged site: SELF on a bone, FIXED or MOBILE in the world (tags.h).");
  MIMIC_FIELD(tag, TagSite, name);
  MIMIC_ENUM_FIELD(tag, TagSite, type, TagTypeName, ParseTagType);
  MIMIC_FIELD(tag, TagSite, bone);
  MIMIC_FIELD(tag, TagSite, offset_ls);
  MIMIC_FIELD(tag, TagSite, location_ws);
  MIMIC_FIELD(tag, TagSite, rotation_ws);
  MIMIC_FIELD(tag, TagSite, figure_ss);
  MIMIC_FIELD(tag, TagSite, epsilon);
  MIMIC_ENUM_FIELD(tag, TagSite, initial_status, MobileStatusName, ParseMobileStatus);
  MIMIC_FIELD(tag, TagSite, initial_carrier);
  Fields(tag);

  auto zc = pyb::class_<ZeroCrossingSettings>(m, "ZeroCrossingSettings", "Speed extrema (zero_crossings.h).");
  MIMIC_FIELD(zc, ZeroCrossingSettings, min_prominence);
  MIMIC_FIELD(zc, ZeroCrossingSettings, still_band);
  MIMIC_FIELD(zc, ZeroCrossingSettings, rest_speed);
  MIMIC_FIELD(zc, ZeroCrossingSettings, offset_fraction);
  Fields(zc);
  auto c = pyb::class_<ConstraintSettings>(m, "ConstraintSettings", "Spatial constraints (constraints.h).");
  MIMIC_FIELD(c, ConstraintSettings, smoothing_sigma_s);
  MIMIC_FIELD(c, ConstraintSettings, zero_crossings);
  MIMIC_FIELD(c, ConstraintSettings, default_epsilon);
  MIMIC_FIELD(c, ConstraintSettings, max_contact_speed);
  MIMIC_FIELD(c, ConstraintSettings, hold_max_speed);
  MIMIC_FIELD(c, ConstraintSettings, contacts_at_speed_maxima);
  MIMIC_FIELD(c, ConstraintSettings, surface_contacts);
  MIMIC_FIELD(c, ConstraintSettings, surface_epsilon);
  Fields(c);
  auto g = pyb::class_<GazeSettings>(m, "GazeSettings", "Gaze constraints (gaze.h).");
  MIMIC_FIELD(g, GazeSettings, smoothing_sigma_s);
  MIMIC_FIELD(g, GazeSettings, zero_crossings);
  MIMIC_FIELD(g, GazeSettings, max_fixation_speed);
  MIMIC_FIELD(g, GazeSettings, max_distance);
  MIMIC_FIELD(g, GazeSettings, cone_deg);
  Fields(g);
  auto a = pyb::class_<AbstractionSettings>(m, "AbstractionSettings", "What abstract() looks for (abstraction.h).");
  MIMIC_FIELD(a, AbstractionSettings, constraints);
  MIMIC_FIELD(a, AbstractionSettings, gaze);
  MIMIC_FIELD(a, AbstractionSettings, find_gaze);
  MIMIC_FIELD(a, AbstractionSettings, line_of_sight);
  Fields(a);
}

pyb::dict ExtremaDict(const std::vector<SpeedExtremum>& ex) {
  const pyb::ssize_t n = static_cast<pyb::ssize_t>(ex.size());
  pyb::array_t<int> frame(n), kind(n), first(n), last(n);
  Array speed = NewArray({n});
  for (pyb::ssize_t i = 0; i < n; ++i) {
    frame.mutable_at(i) = ex[i].frame;
    kind.mutable_at(i) = static_cast<int>(ex[i].kind);
    first.mutable_at(i) = ex[i].first_frame;
    last.mutable_at(i) = ex[i].last_frame;
    speed.mutable_at(i) = ex[i].speed;
  }
  pyb::dict d;
  d["frame"] = frame;
  d["kind"] = kind;
  d["speed"] = speed;
  d["first_frame"] = first;
  d["last_frame"] = last;
  return d;
}

pyb::dict FilteredDict(const FilteredTrajectory& f) {
  const pyb::ssize_t n = static_cast<pyb::ssize_t>(f.position.size());
  Array p = NewArray({n, 3}), v = NewArray({n, 3}), a = NewArray({n, 3}), s = NewArray({n}), ta = NewArray({n});
  FromVec3(f.position, p.mutable_data());
  FromVec3(f.velocity, v.mutable_data());
  FromVec3(f.acceleration, a.mutable_data());
  std::copy(f.speed.begin(), f.speed.end(), s.mutable_data());
  std::copy(f.tangential_acceleration.begin(), f.tangential_acceleration.end(), ta.mutable_data());
  pyb::dict d;
  d["position"] = p;
  d["velocity"] = v;
  d["acceleration"] = a;
  d["speed"] = s;
  d["tangential_acceleration"] = ta;
  return d;
}

pyb::dict SightDict(const Skeleton& s, const LineOfSight& l) {
  pyb::dict d;
  d["head"] = l.head;
  d["head_name"] = l.head >= 0 && l.head < s.num_joints() ? pyb::cast(s.names[l.head]) : pyb::none();
  d["eyes"] = l.eyes;
  d["origin"] = FromVec(l.origin_ls);
  d["forward"] = FromVec(l.forward_ls);
  return d;
}

pyb::dict ResultDict(const Skeleton& skel, const std::vector<Sensor>& sensors, const std::vector<TagSite>& tags,
                     const AbstractionResult& r) {
  pyb::list constraints;
  for (const SpatialConstraint& c : r.constraints) {
    pyb::dict d;
    d["id"] = c.id;
    d["kind"] = "SPATIAL";
    d["frame"] = c.frame;
    d["hold"] = pyb::make_tuple(c.hold_start, c.hold_end);
    d["event_frame"] = c.event_frame;
    d["sensor"] = sensors[c.sensor].name;
    d["sensor_index"] = c.sensor;
    d["tag"] = tags[c.tag].name;
    d["tag_index"] = c.tag;
    d["type"] = TagTypeName(c.type);
    d["action"] = ConstraintActionName(c.action);
    d["released_tag"] = c.released_tag >= 0 ? pyb::cast(tags[c.released_tag].name) : pyb::none();
    d["location_ws"] = FromVec(c.location_ws);
    d["location"] = FromVec(c.location);
    d["bone"] = c.bone >= 0 ? pyb::cast(skel.names[c.bone]) : pyb::none();
    d["distance"] = c.distance;
    d["on_surface"] = c.on_surface;
    d["surface_point"] = c.on_surface ? pyb::object(FromVec(c.surface_point)) : pyb::none();
    d["surface_normal"] = c.on_surface ? pyb::object(FromVec(c.surface_normal)) : pyb::none();
    if (c.on_surface) {  // the figure where it was touched (at rest: FIXED, or MOBILE not carried)
      const OrientedBox b = WorldFigure(tags[c.tag], r.tags, c.frame, c.tag);
      pyb::dict box;
      box["center"] = FromVec(b.center);
      box["size"] = FromVec(Eigen::Vector3d(2.0 * b.half_extents));
      box["rotation"] = FromQ(b.rotation);
      d["surface"] = box;
    } else {
      d["surface"] = pyb::none();
    }
    constraints.append(d);
  }
  pyb::list gaze;
  for (const GazeConstraint& g : r.gaze) {
    pyb::dict d;
    d["id"] = g.id;
    d["kind"] = "GAZE";
    d["frame"] = g.frame;
    d["event_frame"] = g.event_frame;
    d["tag"] = tags[g.tag].name;
    d["tag_index"] = g.tag;
    d["point"] = FromVec(g.point_ws);
    d["distance"] = g.distance;
    d["angular_offset_deg"] = g.offset_rad * 180.0 / 3.14159265358979323846;
    gaze.append(d);
  }
  pyb::list carries;
  for (const CarryInterval& c : r.carries) {
    pyb::dict d;
    d["tag"] = tags[c.tag].name;
    d["sensor"] = sensors[c.sensor].name;
    d["start"] = c.start;
    d["end"] = c.end;
    d["grasp_offset"] = FromVec(c.grasp_offset_ls);
    d["grasp_rotation"] = FromQ(c.grasp_rotation_ls);
    carries.append(d);
  }
  pyb::list near_misses;
  for (const NearMiss& m : r.near_misses) {
    pyb::dict d;
    d["sensor"] = sensors[m.sensor].name;
    d["sensor_index"] = m.sensor;
    d["tag"] = tags[m.tag].name;
    d["tag_index"] = m.tag;
    d["distance"] = m.distance;
    d["frame"] = m.frame;
    d["threshold"] = m.threshold;
    d["stopped"] = m.stopped;
    d["to_surface"] = m.to_surface;
    near_misses.append(d);
  }
  const pyb::ssize_t nf = r.tags.num_frames, nt = r.tags.num_tags, ns = static_cast<pyb::ssize_t>(r.sensors.size());
  Array sites = NewArray({nf, nt, 3}), rots = NewArray({nf, nt, 4});
  FromVec3(r.tags.sites_ws, sites.mutable_data());
  FromQuat(r.tags.rotations_ws, rots.mutable_data());
  pyb::array_t<int> carrier({nf, nt});
  std::copy(r.tags.carrier.begin(), r.tags.carrier.end(), carrier.mutable_data());
  Array sensor_pos = NewArray({ns, nf, 3}), sensor_speed = NewArray({ns, nf});
  pyb::list sensor_extrema;
  for (pyb::ssize_t s = 0; s < ns; ++s) {
    FromVec3(r.sensors[s].filtered.position, sensor_pos.mutable_data() + s * nf * 3);
    std::copy(r.sensors[s].filtered.speed.begin(), r.sensors[s].filtered.speed.end(),
              sensor_speed.mutable_data() + s * nf);
    sensor_extrema.append(ExtremaDict(r.sensors[s].extrema));
  }
  Array gaze_speed = NewArray({static_cast<pyb::ssize_t>(r.gaze_analysis.direction.speed.size())});
  std::copy(r.gaze_analysis.direction.speed.begin(), r.gaze_analysis.direction.speed.end(), gaze_speed.mutable_data());

  pyb::dict out;
  out["constraints"] = constraints;
  out["gaze"] = gaze;
  out["carries"] = carries;
  out["near_misses"] = near_misses;
  out["tag_sites"] = sites;
  out["tag_rotations"] = rots;
  out["tag_carrier"] = carrier;
  out["sensor_positions"] = sensor_pos;
  out["sensor_speed"] = sensor_speed;
  out["sensor_extrema"] = sensor_extrema;
  out["gaze_speed"] = gaze_speed;
  out["gaze_extrema"] = ExtremaDict(r.gaze_analysis.extrema);
  out["line_of_sight"] = SightDict(skel, r.line_of_sight);
  out["warnings"] = r.warnings;
  return out;
}

const char* kAbstractDoc = R"doc(Abstract one clip: spatial and gaze constraints (paper §3, §4, §6).

sensors: [Sensor]; tags: [TagSite] (their names unique).
settings: an AbstractionSettings (None: its defaults).
Returns a dict: constraints (list of dicts: id, kind 'SPATIAL', frame, hold (start, end), event_frame, sensor,
  sensor_index, tag, tag_index, type, action 'CONTACT'|'GRASP'|'RELEASE', released_tag, location_ws (3,),
  location (3,) [SELF: bone frame of `bone`; else world], bone, distance, on_surface, surface_point (3,) and
  surface_normal (3,) [None unless on_surface]), near_misses (list of dicts, closest first, for tags no constraint
  names: sensor, sensor_index, tag, tag_index, distance (m), frame, threshold (the tag's epsilon, m), stopped
  (False: the sensor never stops, the closest over every frame), to_surface (distance to the figure, else to the
  site)), gaze (list of dicts: id, kind 'GAZE',
  frame, event_frame, tag, tag_index, point (3,), distance), carries (list of dicts: tag, sensor, start, end,
  grasp_offset (3,), grasp_rotation (4,) w,x,y,z), tag_sites (F, T, 3), tag_rotations (F, T, 4) w,x,y,z,
  tag_carrier (F, T) int (-1 = not carried), sensor_positions (S, F, 3) smoothed, sensor_speed (S, F) m/s,
  sensor_extrema (list of S dicts of arrays frame, kind (0 min, 1 max), speed, first_frame, last_frame),
  gaze_speed (F,) rad/s, gaze_extrema (dict as above), line_of_sight (dict head, head_name, eyes, origin (3,),
  forward (3,) in the head frame), warnings (list of str). Raises InputError (a ValueError) naming the culprit.)doc";

// One abstraction call from Python: sensors, tags and settings converted under the GIL, the
// run (`run(sensors, tags, settings, &context, &result)`) without it, the result as a dict.
template <typename Run>
pyb::dict AbstractWith(const Skeleton& s, std::vector<Sensor> sn, const std::vector<TagSite>& tg,
                       const std::optional<AbstractionSettings>& settings, Run run) {
  for (Sensor& sensor : sn) {  // a sensor's name defaults to its joint's (tags.h)
    if (sensor.name.empty() && sensor.joint >= 0 && sensor.joint < s.num_joints()) sensor.name = s.names[sensor.joint];
  }
  const AbstractionSettings st = settings.value_or(AbstractionSettings());
  AbstractionContext ctx;
  AbstractionResult r;
  Status status;
  {
    pyb::gil_scoped_release release;
    status = run(sn, tg, st, &ctx, &r);
  }
  Check(status);
  return ResultDict(s, sn, tg, r);
}

}  // namespace

void BindAbstraction(pyb::module_& m) {
  BindAbstractionSettings(m);
  m.def(
      "filter_trajectory",
      [](const Array& points, double fps, double sigma_s) {
        const size_t n = Rows(points, 2, 3, "points of shape (F, 3)");
        GaussianKernels k;
        Check(MakeGaussianKernels(sigma_s, fps, &k));
        const std::vector<Eigen::Vector3d> p = ToVec3(points);
        SignalScratch scratch;
        FilteredTrajectory f;
        Check(FilterTrajectory(p.data(), static_cast<int>(n), k, &scratch, &f));
        return FilteredDict(f);
      },
      pyb::arg("points"), pyb::arg("fps"), pyb::arg("sigma_s"),
      "Gaussian smoothing and derivatives of a (F, 3) trajectory at fps, width sigma_s seconds. Returns a dict: "
      "position, velocity (units/s), acceleration (units/s^2) each (F, 3); speed and tangential_acceleration (F,).");

  m.def(
      "speed_extrema",
      [](const Array& speed, const Array& tangential_acceleration, double min_prominence, double still_band,
         double rest_speed, double offset_fraction) {
        CheckShape(speed, {-1}, "speed of shape (F,)");
        CheckShape(tangential_acceleration, {speed.shape(0)}, "tangential_acceleration of shape (F,) like speed");
        ZeroCrossingSettings z{min_prominence, still_band, rest_speed, offset_fraction};
        std::vector<SpeedExtremum> ex;
        Check(FindSpeedExtrema(speed.data(), tangential_acceleration.data(), static_cast<int>(speed.shape(0)), z, &ex));
        return ExtremaDict(ex);
      },
      pyb::arg("speed"), pyb::arg("tangential_acceleration"), pyb::arg("min_prominence") = 0.05,
      pyb::arg("still_band") = 0.03, pyb::arg("rest_speed") = 0.01, pyb::arg("offset_fraction") = 0.03,
      "Zero-crossings with hysteresis: dict of arrays frame, kind (0 minimum, 1 maximum), speed, first_frame, "
      "last_frame (the stop's span for minima), one entry per kept extremum in frame order.");

  m.def(
      "find_line_of_sight",
      [](const Skeleton& s) {
        Result<LineOfSight> r = FindLineOfSight(s);
        Check(r.status);
        return SightDict(s, r.value);
      },
      pyb::arg("skeleton"),
      "Line of sight derived from the rest pose: dict head (index), head_name, eyes (indices), origin (3,) and "
      "forward (3,) unit, both in the head joint's frame.");

  m.def(
      "ray_box_distance",
      [](const Array& origin, const Array& direction, const Array& center, const Array& rotation,
         const Array& half_extents) {
        CheckShape(origin, {3}, "origin of shape (3,)");
        CheckShape(direction, {3}, "direction of shape (3,)");
        CheckShape(center, {3}, "center of shape (3,)");
        CheckShape(rotation, {4}, "rotation of shape (4,) as (w, x, y, z)");
        CheckShape(half_extents, {3}, "half_extents of shape (3,)");
        OrientedBox b;
        b.center = ToVec3(center)[0];
        b.rotation = ToQuat(rotation)[0];
        b.half_extents = ToVec3(half_extents)[0];
        Eigen::Vector3d d = ToVec3(direction)[0];
        if (!(d.norm() > 0.0)) throw pyb::value_error("direction must be non-zero");
        return RayBoxDistance(ToVec3(origin)[0], d.normalized(), b);
      },
      pyb::arg("origin"), pyb::arg("direction"), pyb::arg("center"), pyb::arg("rotation"), pyb::arg("half_extents"),
      "Distance along the ray (direction normalised) to an oriented box's surface, or -1 if it misses or starts "
      "inside. rotation is (w, x, y, z).");

  m.def(
      "self_offset_from_rest_axes",
      [](const Skeleton& s, int bone, const Array& offset) {
        CheckShape(offset, {3}, "offset of shape (3,)");
        if (bone < 0 || bone >= s.num_joints()) throw pyb::value_error("bone index out of range");
        return FromVec(SelfOffsetFromRestAxes(s, bone, ToVec3(offset)[0]));
      },
      pyb::arg("skeleton"), pyb::arg("bone"), pyb::arg("offset"),
      "SELF offset in world axes at the rest pose -> offset in the bone's frame (3,), metres.");

  m.def(
      "abstract",
      [](const Skeleton& s, const Motion& mo, const std::vector<Sensor>& sensors, const std::vector<TagSite>& tags,
         const std::optional<AbstractionSettings>& settings) {
        return AbstractWith(
            s, sensors, tags, settings,
            [&](const std::vector<Sensor>& sn, const std::vector<TagSite>& tg, const AbstractionSettings& st,
                AbstractionContext* ctx, AbstractionResult* r) { return Abstract(s, mo, sn, tg, st, ctx, r); });
      },
      pyb::arg("skeleton"), pyb::arg("motion"), pyb::arg("sensors"), pyb::arg("tags"),
      pyb::arg("settings") = pyb::none(), kAbstractDoc);

  m.def(
      "abstract_track",
      [](const Skeleton& s, const Array& positions, const Array& rotations, double fps,
         const std::vector<Sensor>& sensors, const std::vector<TagSite>& tags,
         const std::optional<AbstractionSettings>& settings) {
        const PoseTrack track = ToPoseTrack(s, positions, rotations);
        return AbstractWith(
            s, sensors, tags, settings,
            [&](const std::vector<Sensor>& sn, const std::vector<TagSite>& tg, const AbstractionSettings& st,
                AbstractionContext* ctx, AbstractionResult* r) { return Abstract(s, track, fps, sn, tg, st, ctx, r); });
      },
      pyb::arg("skeleton"), pyb::arg("positions"), pyb::arg("rotations"), pyb::arg("fps"), pyb::arg("sensors"),
      pyb::arg("tags"), pyb::arg("settings") = pyb::none(),
      "abstract() over precomputed world joint transforms (forward_kinematics output): positions (F, J, 3) metres, "
      "rotations (F, J, 4) (w, x, y, z). Same arguments and result otherwise.");
}

}  // namespace mimic::py
