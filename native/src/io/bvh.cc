#include "mimic/io/bvh.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>

#include <unistd.h>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>
#include <thread>
#include <unordered_set>

#include "mimic/base/math.h"
#include "mimic/base/parallel.h"
#include "mimic/base/rotation.h"
#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

constexpr double kHumanSizeMetres = 1.6;
constexpr int kMaxIndentDepth = 32;

// A cursor over the file text that knows its line number (1-based).
class Scanner {
 public:
  explicit Scanner(std::string_view text) : text_(text) {}

  int line() const { return line_; }
  size_t remaining() const { return text_.size() - pos_; }
  bool at_end() {
    SkipSpace();
    return pos_ >= text_.size();
  }

  // Next whitespace-separated token; braces are tokens of their own.
  std::string_view Token() {
    SkipSpace();
    token_line_ = line_;
    if (pos_ >= text_.size()) return {};
    const size_t start = pos_;
    if (text_[pos_] == '{' || text_[pos_] == '}') return text_.substr(pos_++, 1);
    while (pos_ < text_.size() && !IsSpace(text_[pos_]) && text_[pos_] != '{' && text_[pos_] != '}') ++pos_;
    return text_.substr(start, pos_ - start);
  }
  int token_line() const { return token_line_; }
  // The text not read yet; the line it starts on is line().
  std::string_view Rest() const { return text_.substr(pos_); }

  // The rest of the current line, trimmed, stopping before a '{' (left for Token()).
  std::string_view RestOfLine() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
    const size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r' && text_[pos_] != '{') ++pos_;
    size_t end = pos_;
    while (end > start && (text_[end - 1] == ' ' || text_[end - 1] == '\t')) --end;
    return text_.substr(start, end - start);
  }

  // One data line as a raw view (without its newline); false at end of text.
  bool DataLine(std::string_view* out) {
    if (pos_ >= text_.size()) return false;
    const size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    *out = text_.substr(start, pos_ - start);
    if (pos_ < text_.size()) ++pos_;
    token_line_ = line_;
    ++line_;
    return true;
  }

 private:
  static bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }
  void SkipSpace() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string_view text_;
  size_t pos_ = 0;
  int line_ = 1;
  int token_line_ = 1;
};

// Parses a whole token as a finite double (accepts a leading '+').
bool ParseNumber(std::string_view tok, double* out) {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const char* end = tok.data() + tok.size();
  auto [ptr, ec] = std::from_chars(tok.data(), end, *out);
  return ec == std::errc() && ptr == end && std::isfinite(*out);
}

// A token for a message: at most 40 bytes, bytes outside printable ASCII as \xNN, so a binary
// or non-UTF-8 file still gives a readable one-line message.
std::string Quote(std::string_view tok) {
  std::string out;
  for (unsigned char c : tok.substr(0, 40)) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

// Python's and Blender's strict UTF-8: no overlong forms, no surrogates, nothing past U+10FFFF.
bool IsUtf8(std::string_view s) {
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = s[i];
    size_t extra = 0;
    unsigned char lo = 0x80, hi = 0xbf;  // allowed range of the second byte
    if (c < 0x80) {
      extra = 0;
    } else if (c >= 0xc2 && c <= 0xdf) {
      extra = 1;
    } else if (c >= 0xe0 && c <= 0xef) {
      extra = 2;
      if (c == 0xe0) lo = 0xa0;
      if (c == 0xed) hi = 0x9f;
    } else if (c >= 0xf0 && c <= 0xf4) {
      extra = 3;
      if (c == 0xf0) lo = 0x90;
      if (c == 0xf4) hi = 0x8f;
    } else {
      return false;
    }
    if (s.size() - i <= extra) return false;
    for (size_t k = 1; k <= extra; ++k) {
      const unsigned char b = s[i + k];
      if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xbf)) return false;
    }
    i += extra + 1;
  }
  return true;
}

Status LineError(int line, const std::string& what) {
  return Status::Parse("line " + std::to_string(line) + ": " + what);
}

bool ParseChannel(std::string_view tok, BvhChannel* out) {
  std::string t(tok);
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  static const char* kNames[] = {"xposition", "yposition", "zposition", "xrotation", "yrotation", "zrotation"};
  for (int i = 0; i < 6; ++i) {
    if (t == kNames[i]) {
      *out = static_cast<BvhChannel>(i);
      return true;
    }
  }
  return false;
}

const char* ChannelName(BvhChannel c) {
  static const char* kNames[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
  return kNames[static_cast<int>(c)];
}

bool IsRotation(BvhChannel c) { return static_cast<int>(c) >= 3; }
int AxisOf(BvhChannel c) { return static_cast<int>(c) % 3; }

// The hierarchy as written in the file (file units and axes).
struct RawHierarchy {
  Skeleton skeleton;
  std::vector<std::vector<BvhChannel>> channels;
  std::vector<std::string> warnings;
};

Status ParseHierarchy(Scanner& sc, RawHierarchy* out) {
  std::string_view tok = sc.Token();
  if (tok != "HIERARCHY") {
    return LineError(sc.token_line(),
                     tok.empty() ? "empty file, expected HIERARCHY" : "expected HIERARCHY, found '" + Quote(tok) + "'");
  }
  Skeleton& skel = out->skeleton;
  std::unordered_set<std::string> names;
  // Open blocks: a joint index, or kEndSite for an End Site block.
  constexpr int kEndSite = -1;
  std::vector<int> stack;
  bool root_done = false;
  auto expect_brace = [&](const char* after) -> Status {
    if (sc.Token() != "{") return LineError(sc.token_line(), std::string("expected '{' after ") + after);
    return Status::Ok();
  };
  while (!root_done) {
    tok = sc.Token();
    const int line = sc.token_line();
    if (tok.empty()) return LineError(line, "file ends inside the HIERARCHY (missing '}' or MOTION)");
    if (tok == "ROOT" || tok == "JOINT") {
      const bool is_root = tok == "ROOT";
      if (is_root && !stack.empty()) return LineError(line, "ROOT inside another joint");
      if (!is_root && stack.empty()) return LineError(line, "JOINT outside the ROOT block");
      if (!stack.empty() && stack.back() == kEndSite) return LineError(line, "JOINT inside an End Site");
      if (is_root && skel.num_joints() > 0)
        return LineError(line, "a second ROOT (only one skeleton per file is supported)");
      std::string name(sc.RestOfLine());
      if (name.empty()) return LineError(line, std::string(is_root ? "ROOT" : "JOINT") + " without a name");
      if (!IsUtf8(name)) return LineError(line, "joint name '" + Quote(name) + "' is not UTF-8 text");
      if (!names.insert(name).second) {
        std::string unique;
        for (int k = 1;; ++k) {
          char suffix[16];
          std::snprintf(suffix, sizeof(suffix), ".%03d", k);
          unique = name + suffix;
          if (names.insert(unique).second) break;
        }
        out->warnings.push_back("line " + std::to_string(line) + ": duplicate joint name '" + name + "' renamed '" +
                                unique + "'");
        name = unique;
      }
      if (Status s = expect_brace(is_root ? "ROOT" : "JOINT"); !s.ok()) return s;
      const int parent = stack.empty() ? -1 : stack.back();
      stack.push_back(skel.AddJoint(name, parent, Eigen::Vector3d::Zero()));
      out->channels.emplace_back();
    } else if (tok == "End") {
      if (stack.empty() || stack.back() == kEndSite) return LineError(line, "End Site outside a joint");
      if (sc.Token() != "Site") return LineError(line, "expected 'Site' after 'End'");
      if (Status s = expect_brace("End Site"); !s.ok()) return s;
      const int owner = stack.back();
      if (skel.has_end_site[owner]) {
        out->warnings.push_back("line " + std::to_string(line) + ": joint '" + skel.names[owner] +
                                "' has more than one End Site; the first is kept");
      }
      stack.push_back(kEndSite);
    } else if (tok == "OFFSET") {
      if (stack.empty()) return LineError(line, "OFFSET outside a joint");
      Eigen::Vector3d v;
      for (int i = 0; i < 3; ++i) {
        const std::string_view num = sc.Token();
        if (!ParseNumber(num, &v[i])) {
          return LineError(sc.token_line(), "OFFSET needs three finite numbers, found '" + Quote(num) + "'");
        }
      }
      if (stack.back() == kEndSite) {
        const int owner = stack[stack.size() - 2];
        if (!skel.has_end_site[owner]) {
          skel.end_sites_ls[owner] = v;
          skel.has_end_site[owner] = 1;
        }
      } else {
        skel.rest_offsets_ls[stack.back()] = v;
      }
    } else if (tok == "CHANNELS") {
      if (stack.empty() || stack.back() == kEndSite) return LineError(line, "CHANNELS outside a joint");
      const std::string_view count_tok = sc.Token();
      double count_d = 0;
      if (!ParseNumber(count_tok, &count_d) || count_d < 0 || count_d > 6 || count_d != std::floor(count_d)) {
        return LineError(sc.token_line(), "CHANNELS needs a count from 0 to 6, found '" + Quote(count_tok) + "'");
      }
      auto& chans = out->channels[stack.back()];
      chans.clear();
      bool seen[6] = {false, false, false, false, false, false};
      for (int i = 0; i < static_cast<int>(count_d); ++i) {
        const std::string_view ch = sc.Token();
        BvhChannel c;
        if (ch == "JOINT" || ch == "End" || ch == "}" || ch == "{" || ch == "OFFSET" || ch == "CHANNELS" ||
            ch.empty()) {
          return LineError(line, "CHANNELS " + std::to_string(static_cast<int>(count_d)) + " lists only " +
                                     std::to_string(i) + " channel names");
        }
        if (!ParseChannel(ch, &c)) {
          return LineError(sc.token_line(), "unknown channel '" + Quote(ch) + "' (expected Xposition ... Zrotation)");
        }
        if (seen[static_cast<int>(c)]) return LineError(sc.token_line(), "channel '" + Quote(ch) + "' listed twice");
        seen[static_cast<int>(c)] = true;
        chans.push_back(c);
      }
    } else if (tok == "}") {
      if (stack.empty()) return LineError(line, "unmatched '}'");
      stack.pop_back();
      if (stack.empty()) root_done = true;
    } else if (tok == "MOTION") {
      return LineError(line,
                       stack.empty() ? "MOTION before any ROOT" : "MOTION inside an open joint block (missing '}')");
    } else {
      return LineError(line, "unexpected '" + Quote(tok) + "' in HIERARCHY");
    }
  }
  // Further ROOTs would follow here; say so rather than silently dropping them.
  return Status::Ok();
}

struct MotionHeader {
  int header_frames = 0;
  double frame_time = 0.0;
};

// "MOTION", "Frames: N", "Frame Time: T" and the rest of that line; the scanner is left at the
// first data line.
Status ParseMotionHeader(Scanner& sc, MotionHeader* out) {
  std::string_view tok = sc.Token();
  if (tok == "ROOT") return LineError(sc.token_line(), "a second ROOT (only one skeleton per file is supported)");
  if (tok != "MOTION") {
    return LineError(sc.token_line(),
                     tok.empty() ? "file ends before MOTION" : "expected MOTION, found '" + Quote(tok) + "'");
  }
  tok = sc.Token();
  if (tok == "Frames") {
    if (sc.Token() != ":") return LineError(sc.token_line(), "expected 'Frames:'");
  } else if (tok != "Frames:")
    return LineError(sc.token_line(), "expected 'Frames:' after MOTION");
  tok = sc.Token();
  double frames_d;
  if (!ParseNumber(tok, &frames_d) || frames_d < 0 || frames_d != std::floor(frames_d)) {
    return LineError(sc.token_line(), "Frames: needs a whole number, found '" + Quote(tok) + "'");
  }
  if (frames_d > 2e9) return LineError(sc.token_line(), "Frames: " + Quote(tok) + " is more than 2000000000 frames");
  out->header_frames = static_cast<int>(frames_d);
  if (sc.Token() != "Frame") return LineError(sc.token_line(), "expected 'Frame Time:'");
  tok = sc.Token();
  if (tok == "Time") {
    if (sc.Token() != ":") return LineError(sc.token_line(), "expected 'Frame Time:'");
  } else if (tok != "Time:")
    return LineError(sc.token_line(), "expected 'Frame Time:'");
  tok = sc.Token();
  if (!ParseNumber(tok, &out->frame_time) || out->frame_time <= 0.0) {
    return LineError(sc.token_line(), "Frame Time: needs a positive number, found '" + Quote(tok) + "'");
  }
  std::string_view line_text;
  sc.DataLine(&line_text);  // the rest of the "Frame Time" line
  return Status::Ok();
}

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

// A stretch of data lines one thread parses: text, its first line number and first frame index.
struct DataChunk {
  std::string_view text;
  int first_line = 0;
  int first_frame = 0;
  int frames = 0;  // non-blank lines in it
};

// Splits the data lines into up to `parts` chunks of about equal size at line starts, counting
// frames (non-blank lines). Counting stops after the first non-blank line too short to hold
// `total_channels` values ("0 " each): parsing fails there, so nothing beyond it is allocated for
// (the header's claim is never trusted for allocation either).
std::vector<DataChunk> SplitDataLines(std::string_view data, int first_line, int total_channels, int parts) {
  const size_t min_length = 2 * static_cast<size_t>(total_channels) - 1;
  const size_t target = data.size() / static_cast<size_t>(std::max(parts, 1)) + 1;
  std::vector<DataChunk> chunks(1);
  chunks[0].first_line = first_line;
  size_t pos = 0, chunk_start = 0;
  int line = first_line, frame = 0;
  while (pos < data.size()) {
    if (pos - chunk_start >= target && static_cast<int>(chunks.size()) < parts) {
      chunks.back().text = data.substr(chunk_start, pos - chunk_start);
      chunks.push_back({{}, line, frame, 0});
      chunk_start = pos;
    }
    const void* nl = std::memchr(data.data() + pos, '\n', data.size() - pos);
    const size_t end = nl ? static_cast<size_t>(static_cast<const char*>(nl) - data.data()) : data.size();
    size_t first = pos;
    while (first < end && IsBlank(data[first])) ++first;
    pos = nl ? end + 1 : end;
    ++line;
    if (first == end) continue;
    ++frame;
    ++chunks.back().frames;
    if (end - first < min_length) break;
  }
  chunks.back().text = data.substr(chunk_start, pos - chunk_start);
  return chunks;
}

// Parses one chunk's lines; each complete line of values goes to convert(frame, values).
// Stops at the chunk's first bad line with its message in *error (line-numbered).
template <class Convert>
Status ParseDataChunk(const DataChunk& chunk, int total_channels, const Convert& convert) {
  std::vector<double> row(static_cast<size_t>(total_channels));
  const char* p = chunk.text.data();
  const char* const text_end = p + chunk.text.size();
  int line = chunk.first_line, frame = chunk.first_frame;
  while (p < text_end) {
    const void* nl = std::memchr(p, '\n', static_cast<size_t>(text_end - p));
    const char* end = nl ? static_cast<const char*>(nl) : text_end;
    int count = 0;
    while (true) {
      while (p < end && IsBlank(*p)) ++p;
      if (p >= end) break;
      const char* tok_end = p;
      while (tok_end < end && !IsBlank(*tok_end)) ++tok_end;
      double v;
      if (!ParseNumber(std::string_view(p, tok_end - p), &v)) {
        return LineError(
            line, "bad value '" + Quote(std::string_view(p, tok_end - p)) + "' in frame " + std::to_string(frame + 1));
      }
      if (count < total_channels) row[count] = v;
      ++count;
      p = tok_end;
    }
    if (count != 0) {
      if (count != total_channels) {
        return LineError(line, "frame " + std::to_string(frame + 1) + " has " + std::to_string(count) +
                                   " values, the hierarchy declares " + std::to_string(total_channels) + " channels");
      }
      convert(frame, row.data());
      ++frame;
    }
    p = nl ? end + 1 : end;
    ++line;
  }
  return Status::Ok();
}

// Below this many bytes of data lines one thread parses them all (a thread costs ~50 us).
constexpr size_t kParallelParseBytes = 1 << 20;

double RestExtent(const Skeleton& raw) {
  const int n = raw.num_joints();
  std::vector<Eigen::Vector3d> pos(n);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (int j = 0; j < n; ++j) {
    const int p = raw.parents[j];
    pos[j] = p < 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(pos[p] + raw.rest_offsets_ls[j]);
    lo = lo.cwiseMin(pos[j]);
    hi = hi.cwiseMax(pos[j]);
    if (raw.has_end_site[j]) {
      const Eigen::Vector3d e = pos[j] + raw.end_sites_ls[j];
      lo = lo.cwiseMin(e);
      hi = hi.cwiseMax(e);
    }
  }
  return (hi - lo).maxCoeff();
}

}  // namespace

BvhUnits DetectBvhUnits(double body_extent) {
  struct Candidate {
    double metres;
    const char* name;
  };
  static const Candidate kUnits[] = {{1.0, "m"}, {0.01, "cm"}, {0.001, "mm"}, {0.0254, "inch"}, {0.0254 / 0.45, "cmu"}};
  BvhUnits best{1.0, "m"};
  if (!(body_extent > 0.0) || !std::isfinite(body_extent)) return best;
  double best_err = 1e300;
  for (const Candidate& c : kUnits) {
    const double err = std::abs(std::log(body_extent * c.metres / kHumanSizeMetres));
    if (err < best_err) {
      best_err = err;
      best = {c.metres, c.name};
    }
  }
  return best;
}

namespace {

Result<BvhClip> ReadBvhView(std::string_view text, const BvhReadOptions& options) {
  if (text.find('\0') != std::string_view::npos) return Status::Parse("not a text file (NUL byte)");
  Scanner sc(text);
  RawHierarchy raw;
  if (Status s = ParseHierarchy(sc, &raw); !s.ok()) return s;
  int total_channels = 0;
  for (const auto& c : raw.channels) total_channels += static_cast<int>(c.size());
  MotionHeader header;
  BvhClip clip;
  clip.warnings = raw.warnings;
  if (Status s = ParseMotionHeader(sc, &header); !s.ok()) return s;
  if (total_channels == 0) return Status::Parse("the hierarchy declares no CHANNELS");

  // Units and axes first: each data line is converted as it is parsed, with no table of raw values.
  clip.body_extent = RestExtent(raw.skeleton);
  std::string unit_warning;
  if (options.unit_scale > 0.0) {
    clip.units = {options.unit_scale, "override"};
  } else {
    clip.units = DetectBvhUnits(clip.body_extent);
    const double size_m = clip.body_extent * clip.units.metres_per_unit;
    if (size_m < 0.5 || size_m > 3.0) {
      unit_warning = "body size " + std::to_string(size_m) + " m after unit detection (" + clip.units.name +
                     ") is not human; pass an explicit scale";
    }
  }
  const double k = clip.units.metres_per_unit;
  const Eigen::Matrix3d axes = options.to_z_up ? YUpToZUp() : Eigen::Matrix3d::Identity();
  auto to_world_q = [&](const Eigen::Quaterniond& q) { return options.to_z_up ? YUpToZUp(q) : q; };
  const int nj = raw.skeleton.num_joints();

  const std::string_view data = sc.Rest();
  const int threads = data.size() < kParallelParseBytes ? 1 : MaxThreads();
  const std::vector<DataChunk> chunks = SplitDataLines(data, sc.line(), total_channels, threads);
  int frames = 0;
  for (const DataChunk& c : chunks) frames += c.frames;

  double fps = 1.0 / header.frame_time;
  if (fps >= 1.0 && std::abs(fps - std::round(fps)) < 0.01) fps = std::round(fps);  // "0.0083333" means 120
  Motion& motion = clip.motion;
  motion.fps = fps;
  motion.num_frames = frames;
  motion.num_joints = nj;
  // Uninitialised (Eigen's default constructors): every element is written by its frame's
  // thread, so each thread touches its own part of the fresh memory.
  motion.rotations.resize(static_cast<size_t>(frames) * nj);
  motion.translations.resize(static_cast<size_t>(frames) * nj);
  auto convert = [&](int f, const double* v) {
    for (int j = 0; j < nj; ++j) {
      Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
      Eigen::Vector3d pos = raw.skeleton.rest_offsets_ls[j];
      bool has_pos = false;
      for (BvhChannel c : raw.channels[j]) {
        const double value = *v++;
        if (IsRotation(c)) {
          q = q * Eigen::Quaterniond(Eigen::AngleAxisd(value * kDegToRad, Eigen::Vector3d::Unit(AxisOf(c))));
        } else {
          pos[AxisOf(c)] = value;
          has_pos = true;
        }
      }
      const size_t idx = static_cast<size_t>(f) * nj + j;
      motion.rotations[idx] = to_world_q(q).normalized();
      motion.translations[idx] =
          has_pos ? Eigen::Vector3d(axes * ((pos - raw.skeleton.rest_offsets_ls[j]) * k)) : Eigen::Vector3d::Zero();
    }
  };
  std::vector<Status> status(chunks.size());
  {
    std::vector<std::thread> workers;
    for (size_t c = 1; c < chunks.size(); ++c) {
      workers.emplace_back([&, c] { status[c] = ParseDataChunk(chunks[c], total_channels, convert); });
    }
    status[0] = ParseDataChunk(chunks[0], total_channels, convert);
    for (std::thread& w : workers) w.join();
  }
  for (const Status& st : status) {  // the first bad line in the file, as a serial read finds it
    if (!st.ok()) return st;
  }
  if (frames == 0) return Status::Parse("MOTION holds no frames");
  if (frames != header.header_frames) {
    clip.warnings.push_back("header says " + std::to_string(header.header_frames) + " frames, the file holds " +
                            std::to_string(frames) + "; using " + std::to_string(frames));
  }
  if (!unit_warning.empty()) clip.warnings.push_back(unit_warning);

  clip.skeleton = raw.skeleton;
  for (int j = 0; j < nj; ++j) {
    clip.skeleton.rest_offsets_ls[j] = axes * (raw.skeleton.rest_offsets_ls[j] * k);
    clip.skeleton.end_sites_ls[j] = axes * (raw.skeleton.end_sites_ls[j] * k);
  }
  clip.channels = raw.channels;
  clip.header_frames = header.header_frames;
  if (Status s = clip.skeleton.Validate(); !s.ok()) return s;
  return clip;
}

}  // namespace

Result<BvhClip> ReadBvhText(const std::string& text, const BvhReadOptions& options) {
  return ReadBvhView(text, options);
}

namespace {

// A regular file mapped read-only: parsed in place from the page cache, so the text costs no
// fresh memory (a copy of a 100k-frame clip is 100 MB of new pages). Empty when it cannot be mapped.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return;
    struct stat st;
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      void* p = ::mmap(nullptr, static_cast<size_t>(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p != MAP_FAILED) {
        data_ = p;
        size_ = static_cast<size_t>(st.st_size);
      }
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (data_ != nullptr) ::munmap(data_, size_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  bool ok() const { return data_ != nullptr; }
  std::string_view text() const { return {static_cast<const char*>(data_), size_}; }

 private:
  void* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace

Result<BvhClip> ReadBvhFile(const std::string& path, const BvhReadOptions& options) {
  Result<BvhClip> r;
  if (MappedFile mapped(path); mapped.ok()) {
    r = ReadBvhView(mapped.text(), options);
  } else {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) return Status::Io(path + ": cannot open");
    // One read into a string of the file's size (a stream copy grows and copies it repeatedly).
    const std::streamoff size = in.tellg();
    std::string text;
    if (size > 0) {
      text.resize(static_cast<size_t>(size));
      in.seekg(0);
      in.read(text.data(), size);
    }
    if (in.bad() || (size > 0 && in.gcount() != size)) return Status::Io(path + ": read error");
    r = ReadBvhView(text, options);
  }
  if (!r.ok()) {
    // "<path>:line N: problem" like a compiler; "<path>: problem" when there is no line.
    const bool has_line = r.status.message.rfind("line ", 0) == 0;
    r.status.message = path + (has_line ? ":" : ": ") + r.status.message;
  }
  for (auto& w : r.value.warnings) w = path + ": " + w;
  return r;
}

namespace {

void AppendNumber(std::string* out, double v, int decimals) {
  char buf[64];
  if (std::abs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0.0;  // no "-0.000000"
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::fixed, decimals);
  if (ec != std::errc()) {
    out->append("0");
    return;
  }
  out->append(buf, ptr);
}

// The layout the writer uses for joint j: the given one when it is writable, else the default.
std::vector<BvhChannel> WritableLayout(const std::vector<std::vector<BvhChannel>>& channels, int j,
                                       bool animated_translation) {
  if (j < static_cast<int>(channels.size())) {
    const auto& c = channels[j];
    int rot = 0, pos = 0;
    bool axis_seen[3] = {false, false, false};
    bool distinct = true;
    for (BvhChannel ch : c) {
      if (IsRotation(ch)) {
        ++rot;
        if (axis_seen[AxisOf(ch)]) distinct = false;
        axis_seen[AxisOf(ch)] = true;
      } else {
        ++pos;
      }
    }
    if (rot == 3 && distinct && (pos == 3 || (pos == 0 && !animated_translation))) return c;
  }
  using C = BvhChannel;
  if (j == 0 || animated_translation) return {C::kXpos, C::kYpos, C::kZpos, C::kZrot, C::kXrot, C::kYrot};
  return {C::kZrot, C::kXrot, C::kYrot};
}

}  // namespace

Status WriteBvhText(const Skeleton& skeleton, const Motion& motion,
                    const std::vector<std::vector<BvhChannel>>& channels, const BvhWriteOptions& options,
                    std::string* out) {
  if (!(options.metres_per_unit > 0.0)) return Status::Invalid("BVH unit must be positive");
  if (options.decimals < 1 || options.decimals > 12) return Status::Invalid("BVH decimals must be 1..12");
  const int nj = skeleton.num_joints();
  // BVH has no rest rotations: fold them into the motion (world-aligned rest frames).
  Skeleton skel;
  Motion m;
  if (Status s = ReorientRest(skeleton, motion, std::vector<Eigen::Quaterniond>(nj, Eigen::Quaterniond::Identity()),
                              &skel, &m);
      !s.ok()) {
    return s;
  }
  const double inv = 1.0 / options.metres_per_unit;
  const Eigen::Matrix3d axes =
      options.from_z_up ? Eigen::Matrix3d(YUpToZUp().transpose()) : Eigen::Matrix3d::Identity();
  auto to_file_q = [&](const Eigen::Quaterniond& q) { return options.from_z_up ? ZUpToYUp(q) : q; };

  std::vector<char> animated(nj, 0);
  for (size_t i = 0; i < m.translations.size(); ++i) {
    if (m.translations[i].squaredNorm() > 0.0) animated[i % nj] = 1;
  }
  std::vector<std::vector<BvhChannel>> layout(nj);
  for (int j = 0; j < nj; ++j) layout[j] = WritableLayout(channels, j, animated[j] != 0);

  const auto children = skel.Children();
  std::string& s = *out;
  s.clear();
  s.reserve(static_cast<size_t>(m.num_frames) * nj * 3 * (options.decimals + 6) + 4096);
  s += "HIERARCHY\n";
  auto write_offset = [&](const std::string& indent, const Eigen::Vector3d& v_ws) {
    const Eigen::Vector3d v = axes * v_ws * inv;
    s += indent + "OFFSET ";
    for (int i = 0; i < 3; ++i) {
      AppendNumber(&s, v[i], options.decimals);
      s += i < 2 ? " " : "\n";
    }
  };
  // Depth-first with an explicit stack, so depth is unbounded.
  struct Item {
    int joint;
    bool close;
  };
  std::vector<Item> stack{{0, false}};
  std::vector<int> depth(nj, 0);
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    const int j = it.joint;
    // Indentation is capped so absurdly deep hierarchies stay linear in size.
    const std::string indent(static_cast<size_t>(std::min(depth[j], kMaxIndentDepth)) * 2, ' ');
    if (it.close) {
      if (children[j].empty()) {
        s += indent + "  End Site\n" + indent + "  {\n";
        write_offset(indent + "    ", skel.has_end_site[j] ? skel.end_sites_ls[j] : Eigen::Vector3d::Zero());
        s += indent + "  }\n";
      }
      s += indent + "}\n";
      continue;
    }
    s += indent + (j == 0 ? "ROOT " : "JOINT ") + skel.names[j] + "\n" + indent + "{\n";
    write_offset(indent + "  ", skel.rest_offsets_ls[j]);
    s += indent + "  CHANNELS " + std::to_string(layout[j].size());
    for (BvhChannel c : layout[j]) s += std::string(" ") + ChannelName(c);
    s += "\n";
    stack.push_back({j, true});
    for (auto c = children[j].rbegin(); c != children[j].rend(); ++c) {
      depth[*c] = depth[j] + 1;
      stack.push_back({*c, false});
    }
  }
  // BVH data lists joints in file (depth-first) order, which is our index order.
  s += "MOTION\nFrames: " + std::to_string(m.num_frames) + "\nFrame Time: ";
  AppendNumber(&s, 1.0 / m.fps, 8);
  s += "\n";
  std::vector<Eigen::Vector3d> previous(nj, Eigen::Vector3d::Zero());
  for (int f = 0; f < m.num_frames; ++f) {
    bool first = true;
    for (int j = 0; j < nj; ++j) {
      const size_t idx = static_cast<size_t>(f) * nj + j;
      const Eigen::Vector3d pos = axes * (skel.rest_offsets_ls[j] + m.translations[idx]) * inv;
      EulerOrder order;
      order.count = 0;
      for (BvhChannel c : layout[j]) {
        if (IsRotation(c)) order.axes[order.count++] = AxisOf(c);
      }
      const Eigen::Vector3d e =
          QuatToEulerNear(to_file_q(m.rotations[idx]), order, previous[j] * kDegToRad) / kDegToRad;
      previous[j] = e;
      int r = 0;
      for (BvhChannel c : layout[j]) {
        if (!first) s += ' ';
        first = false;
        AppendNumber(&s, IsRotation(c) ? e[r++] : pos[AxisOf(c)], options.decimals);
      }
    }
    s += '\n';
  }
  return Status::Ok();
}

Status WriteFileAtomic(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream outf(tmp, std::ios::binary | std::ios::trunc);
    if (!outf) return Status::Io(path + ": cannot write (directory missing or not writable)");
    outf.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    outf.flush();
    if (!outf) {
      std::remove(tmp.c_str());
      return Status::Io(path + ": write failed (disk full?)");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return Status::Io(path + ": cannot replace the existing file");
  }
  return Status::Ok();
}

Status WriteBvhFile(const std::string& path, const Skeleton& skeleton, const Motion& motion,
                    const std::vector<std::vector<BvhChannel>>& channels, const BvhWriteOptions& options) {
  std::string text;
  if (Status s = WriteBvhText(skeleton, motion, channels, options, &text); !s.ok()) return s;
  return WriteFileAtomic(path, text);
}

}  // namespace mimic
