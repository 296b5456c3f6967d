// Hand model config reader (TOML, format documented in configs/hand/README.md). Every
// user mistake becomes one InputError "<file>:<line>: <table> '<name>': '<key>' <rule>".
#include <cctype>
#include <cmath>
#include <map>
#include <set>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/toml_reader.h"
#include "fingertrack/core/units.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/hand/kinematics.h"
#include "hand_builder.h"

namespace fingertrack::hand {
namespace {

constexpr int kFormatVersion = 1;
const std::set<std::string> kFingers = {"", "thumb", "index", "middle", "ring", "pinky"};

// The hand-specific part of reading a model: which tables and keys a model has, rad / deg
// keys, Euler rotations, names and the references between bones, markers and sensors. Values
// and key checks go through core's TomlReader, one per table, whose context names the table
// ("[[bone]] 'index1'").
class ConfigReader {
 public:
  explicit ConfigReader(std::string source) : source_(std::move(source)) {}

  HandModel read(const std::string& text);

 private:
  core::TomlReader reader(const toml::table& t, const std::string& ctx) const {
    return core::TomlReader(t, source_, "", ctx);
  }
  static std::string required_string(core::TomlReader& r, const std::string& key) {
    r.require(key);
    return r.get_string(key, "");
  }
  // Entry i of [[<key>]]: its required, checked 'name' (read with the context "[[key]] #<i+1>"),
  // and a reader of the entry whose messages start "[[key]] '<name>'".
  core::TomlReader named_entry(const toml::table& t, const std::string& key, size_t i,
                               bool allow_dot, std::string* name) const {
    {
      core::TomlReader unnamed = reader(t, "[[" + key + "]] #" + std::to_string(i + 1));
      *name = required_string(unnamed, "name");
    }
    core::TomlReader r = reader(t, "[[" + key + "]] '" + *name + "'");
    check_name(r, *name, allow_dot);
    return r;
  }
  // One of `rad_key` / `deg_key` (or neither); returns the key given ("" for neither) and
  // whether it is degrees.
  static std::string angle_key(core::TomlReader& r, const std::string& rad_key, const std::string& deg_key,
                               bool* degrees);
  // Optional Euler rotation: <base>_deg or <base> (radians) with <base>_order.
  static Eigen::Quaterniond rotation(core::TomlReader& r, const std::string& base);
  static void check_name(const core::TomlReader& r, const std::string& name, bool allow_dot);
  // The [[<key>]] entries of the root; nullptr when absent.
  static const toml::array* entries(core::TomlReader& root, const std::string& key);
  // The index of the bone named by `key`; "'<key>': no bone named ..." otherwise.
  static int bone_of(core::TomlReader& r, const std::string& key, const HandModelBuilder& b);

  void read_model(core::TomlReader& root, HandModelBuilder* b) const;
  void read_shape(core::TomlReader& root, HandModelBuilder* b) const;
  void read_bones(core::TomlReader& root, HandModelBuilder* b);
  // A bone's 'dofs' axes (0 = x), and their 'limits' / 'limits_deg' appended to b->dofs.
  static std::vector<int> read_dof_axes(core::TomlReader& r);
  static void read_dof_limits(core::TomlReader& r, const BoneSpec& bone, int b_idx,
                              const std::vector<int>& axes, HandModelBuilder* b);
  void read_markers(core::TomlReader& root, HandModelBuilder* b) const;
  void read_sensors(core::TomlReader& root, HandModelBuilder* b) const;

  std::string source_;
  // Rest pose of every bone in H, filled while reading bones (for position_H keys).
  std::vector<Eigen::Matrix3d> R_HB_;
  std::vector<Eigen::Vector3d> p_HB_;
};

std::string ConfigReader::angle_key(core::TomlReader& r, const std::string& rad_key,
                                    const std::string& deg_key, bool* degrees) {
  const bool rad = r.has(rad_key), deg = r.has(deg_key);
  if (rad && deg)
    r.fail_rule("keys '" + rad_key + "' and '" + deg_key + "' are exclusive (give one)", deg_key);
  *degrees = deg;
  return deg ? deg_key : rad ? rad_key : "";
}

Eigen::Quaterniond ConfigReader::rotation(core::TomlReader& r, const std::string& base) {
  bool degrees = false;
  const std::string deg_key = base + "_deg", order_key = base + "_order";
  const std::string key = angle_key(r, base, deg_key, &degrees);
  if (key.empty()) {
    if (r.has(order_key)) r.fail(order_key, "needs '" + deg_key + "'");
    return Eigen::Quaterniond::Identity();
  }
  core::EulerOrder order = core::EulerOrder::XYZ;
  if (r.has(order_key)) {
    const std::string text = r.get_string(order_key, "");
    try {
      order = core::parse_euler_order(text, "");
    } catch (const core::InputError& e) {
      r.fail(order_key, std::string(": ") + e.what());
    }
  }
  Eigen::Vector3d e = r.get_vec3(key, Eigen::Vector3d::Zero());
  if (degrees) e *= core::kRadPerDeg;
  return Eigen::Quaterniond(core::euler_to_matrix(e, order)).normalized();
}

void ConfigReader::check_name(const core::TomlReader& r, const std::string& name, bool allow_dot) {
  if (name.empty()) r.fail("name", "must not be empty");
  for (unsigned char c : name) {
    if (std::isspace(c) || std::iscntrl(c) || c == ',' || (!allow_dot && c == '.'))
      r.fail("name", "'" + name + "' may not contain spaces, commas" +
                         (allow_dot ? "" : " or dots") + " (names go into file headers)");
  }
}

const toml::array* ConfigReader::entries(core::TomlReader& root, const std::string& key) {
  if (!root.has(key)) return nullptr;
  const toml::array* a = root.require(key).as_array();
  if (!a || !a->is_array_of_tables())
    root.fail(key, "must be an array of tables, written [[" + key + "]]");
  return a;
}

int ConfigReader::bone_of(core::TomlReader& r, const std::string& key, const HandModelBuilder& b) {
  const std::string bone = required_string(r, key);
  for (int k = 0; k < int(b.bones.size()); ++k)
    if (b.bones[k].name == bone) return k;
  r.fail(key, ": no bone named '" + bone + "'");
}

void ConfigReader::read_model(core::TomlReader& root, HandModelBuilder* b) const {
  if (!root.has("model")) throw core::InputError(root.where(), "[model]: missing required table [model]");
  core::TomlReader r = reader(*root.table("model"), "[model]");
  r.expect_keys({"name", "hand", "format_version", "description"});
  b->name = required_string(r, "name");
  check_name(r, b->name, true);
  b->hand_side = required_string(r, "hand");
  if (b->hand_side != "left" && b->hand_side != "right")
    r.fail("hand", "is '" + b->hand_side + "', expected 'left' or 'right'");
  if (r.has("format_version")) {
    const double fv = r.get_double("format_version", kFormatVersion);
    if (fv != kFormatVersion)
      r.fail("format_version", "is " + std::to_string(fv) + ", this build reads " +
                                   std::to_string(kFormatVersion));
  }
  r.get_string("description", "");
}

void ConfigReader::read_shape(core::TomlReader& root, HandModelBuilder* b) const {
  const toml::table* t = root.table("shape");
  if (!t) return;
  core::TomlReader r = reader(*t, "[shape]");
  r.expect_keys({"length_axis", "width_axis"});
  for (auto [key, axis] : {std::pair<const char*, Eigen::Vector3d*>{"length_axis",
                                                                    &b->length_axis_H},
                           {"width_axis", &b->width_axis_H}}) {
    if (r.has(key)) {
      const Eigen::Vector3d a = r.get_vec3(key, Eigen::Vector3d::Zero());
      if (a.norm() < 1e-9) r.fail(key, "must not be zero");
      *axis = a.normalized();
    }
  }
  if (std::abs(b->length_axis_H.dot(b->width_axis_H)) > 1e-3)
    r.fail_rule("keys 'length_axis' and 'width_axis' must be perpendicular");
}

std::vector<int> ConfigReader::read_dof_axes(core::TomlReader& r) {
  std::vector<int> axes;
  const std::vector<std::string> names = r.get_strings("dofs", {});
  const toml::array* a = r.array("dofs");
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string& ax = names[i];
    if (ax != "x" && ax != "y" && ax != "z")
      r.fail_at(a->get(i), "dofs", ": axis '" + ax + "' is not one of x, y, z");
    const int axis = ax[0] - 'x';
    for (int prev : axes)
      if (prev == axis) r.fail_at(a->get(i), "dofs", ": axis '" + ax + "' is listed twice");
    axes.push_back(axis);
  }
  return axes;
}

void ConfigReader::read_dof_limits(core::TomlReader& r, const BoneSpec& bone, int b_idx,
                                   const std::vector<int>& axes, HandModelBuilder* b) {
  bool degrees = false;
  const std::string lim_key = angle_key(r, "limits", "limits_deg", &degrees);
  if (!axes.empty() && lim_key.empty())
    r.fail_rule("missing required key 'limits_deg' (or 'limits'): one [min, max] per dof");
  if (axes.empty() && !lim_key.empty()) r.fail(lim_key, "given but the bone has no dofs");
  if (lim_key.empty()) return;
  const toml::array& la = *r.array(lim_key);
  if (la.size() != axes.size())
    r.fail(lim_key, "has " + std::to_string(la.size()) +
                        " entries, expected one [min, max] per dof (" +
                        std::to_string(axes.size()) + ")");
  for (size_t d = 0; d < axes.size(); ++d) {
    const toml::node& pair_node = *la.get(d);
    const toml::array* pr = pair_node.as_array();
    if (!pr || pr->size() != 2)
      r.fail_at(&pair_node, lim_key, "entry " + std::to_string(d + 1) + " must be [min, max]");
    DofSpec dof;
    dof.name = bone.name + "." + char('x' + axes[d]);
    dof.bone = b_idx;
    dof.axis = axes[d];
    const double lo = r.element_double(*pr->get(0), lim_key);
    const double hi = r.element_double(*pr->get(1), lim_key);
    const std::string what = "for " + dof.name + ": [" + core::detail::concat(lo) + ", " +
                             core::detail::concat(hi) + "]";
    if (lo > hi) r.fail_at(&pair_node, lim_key, what + " has min > max (a limit needs min <= max)");
    if (lo > 0 || hi < 0)
      r.fail_at(&pair_node, lim_key, what + " excludes 0, the rest pose (a limit needs min <= 0 <= max)");
    const double f = degrees ? core::kRadPerDeg : 1.0;
    dof.lower = lo * f;
    dof.upper = hi * f;
    b->dofs.push_back(dof);
  }
}

void ConfigReader::read_bones(core::TomlReader& root, HandModelBuilder* b) {
  const toml::array* bones = entries(root, "bone");
  if (!bones || bones->empty())
    throw core::InputError(root.where(), "[[bone]]: the model needs at least one [[bone]]");
  if (int(bones->size()) > kMaxKinematicBones)
    throw core::InputError(core::toml_where(source_, bones),
                     "[[bone]]: the model has " + std::to_string(bones->size()) + " bones, at most " +
                         std::to_string(kMaxKinematicBones) +
                         " are supported (kinematics.h kMaxKinematicBones)");
  std::map<std::string, int> index;
  std::set<std::string> all_names;
  for (const toml::node& n : *bones)
    if (const toml::node* nm = n.as_table()->get("name"))
      if (const auto* s = nm->as_string()) all_names.insert(s->get());

  for (size_t i = 0; i < bones->size(); ++i) {
    const toml::table& t = *bones->get(i)->as_table();
    BoneSpec bone;
    core::TomlReader r = named_entry(t, "bone", i, false, &bone.name);
    if (index.count(bone.name)) r.fail("name", ": duplicate bone name '" + bone.name + "'");
    r.expect_keys({"name", "parent", "finger", "offset", "position_H", "rest_euler",
                   "rest_euler_deg", "rest_euler_order", "dofs", "limits", "limits_deg",
                   "radius"});
    const int b_idx = int(i);
    if (i == 0) {
      // The root is the hand frame itself: nothing may move or place it.
      for (const char* k : {"parent", "offset", "position_H", "rest_euler", "rest_euler_deg",
                            "dofs", "limits", "limits_deg", "radius", "finger"})
        if (r.has(k))
          r.fail(k, "is not allowed on the root (the first bone is the hand frame H)");
      R_HB_.push_back(Eigen::Matrix3d::Identity());
      p_HB_.push_back(Eigen::Vector3d::Zero());
      index[bone.name] = b_idx;
      b->bones.push_back(bone);
      continue;
    }
    const std::string parent = required_string(r, "parent");
    auto it = index.find(parent);
    if (it == index.end()) {
      if (all_names.count(parent))
        r.fail("parent", ": bone '" + parent + "' is defined after its child (parents must come first)");
      r.fail("parent", ": no bone named '" + parent + "'");
    }
    bone.parent = it->second;
    const BoneSpec& pb = b->bones[bone.parent];
    bone.finger = pb.finger;  // phalanges inherit their finger
    if (r.has("finger")) {
      bone.finger = r.get_string("finger", "");
      if (!kFingers.count(bone.finger))
        r.fail("finger", "is '" + bone.finger +
                             "', expected one of thumb, index, middle, ring, pinky or \"\"");
    }
    const bool off = r.has("offset"), posH = r.has("position_H");
    if (off && posH) r.fail_rule("keys 'offset' and 'position_H' are exclusive (give one)", "position_H");
    if (!off && !posH) r.fail_rule("missing required key 'offset' (or 'position_H')");
    const Eigen::Matrix3d& R_HP = R_HB_[bone.parent];
    const Eigen::Vector3d& p_HP = p_HB_[bone.parent];
    bone.offset_P = off ? r.get_vec3("offset", Eigen::Vector3d::Zero())
                        : Eigen::Vector3d(R_HP.transpose() *
                                          (r.get_vec3("position_H", Eigen::Vector3d::Zero()) - p_HP));
    bone.R_PB_rest = rotation(r, "rest_euler");
    if (r.has("radius")) {
      bone.radius = r.get_double("radius", 0.0);
      if (bone.radius < 0) r.fail("radius", "must be >= 0 (metres)");
    }

    bone.first_dof = int(b->dofs.size());
    const std::vector<int> axes = read_dof_axes(r);
    read_dof_limits(r, bone, b_idx, axes, b);
    bone.num_dofs = int(axes.size());
    // Evaluated before push_back: R_HP and p_HP refer into the vectors being grown.
    const Eigen::Matrix3d R_HB = R_HP * bone.R_PB_rest.toRotationMatrix();
    const Eigen::Vector3d p_HB = p_HP + R_HP * bone.offset_P;
    R_HB_.push_back(R_HB);
    p_HB_.push_back(p_HB);
    index[bone.name] = b_idx;
    b->bones.push_back(bone);
  }
}

void ConfigReader::read_markers(core::TomlReader& root, HandModelBuilder* b) const {
  const toml::array* markers = entries(root, "marker");
  if (!markers) return;
  std::set<std::string> seen;
  for (size_t i = 0; i < markers->size(); ++i) {
    const toml::table& t = *markers->get(i)->as_table();
    MarkerSpec m;
    core::TomlReader r = named_entry(t, "marker", i, true, &m.name);
    if (!seen.insert(m.name).second) r.fail("name", ": duplicate marker name '" + m.name + "'");
    r.expect_keys({"name", "bone", "position", "position_H", "alignment"});
    m.bone = bone_of(r, "bone", *b);
    const bool p = r.has("position"), pH = r.has("position_H");
    if (p && pH) r.fail_rule("keys 'position' and 'position_H' are exclusive (give one)", "position_H");
    if (!p && !pH) r.fail_rule("missing required key 'position' (or 'position_H')");
    m.p_BM = p ? r.get_vec3("position", Eigen::Vector3d::Zero())
               : Eigen::Vector3d(R_HB_[m.bone].transpose() *
                                 (r.get_vec3("position_H", Eigen::Vector3d::Zero()) - p_HB_[m.bone]));
    m.alignment = r.get_bool("alignment", false);
    if (m.alignment && m.bone != 0)
      r.fail("alignment", ": alignment markers must ride on the root bone '" + b->bones[0].name +
                              "' (they define the rigid hand frame)");
    b->markers.push_back(m);
  }
  int n_align = 0;
  for (const MarkerSpec& m : b->markers) n_align += m.alignment;
  if (n_align > 0 && n_align < 3)
    throw core::InputError(core::toml_where(source_, markers),
                     "[[marker]]: 'alignment': " + std::to_string(n_align) +
                         " alignment markers, a rigid alignment needs at least 3");
}

void ConfigReader::read_sensors(core::TomlReader& root, HandModelBuilder* b) const {
  const toml::array* sensors = entries(root, "sensor");
  if (!sensors) return;
  std::set<std::string> seen;
  for (size_t i = 0; i < sensors->size(); ++i) {
    const toml::table& t = *sensors->get(i)->as_table();
    SensorSpec s;
    core::TomlReader r = named_entry(t, "sensor", i, true, &s.name);
    if (!seen.insert(s.name).second) r.fail("name", ": duplicate sensor name '" + s.name + "'");
    r.expect_keys({"name", "bone", "mount_euler", "mount_euler_deg", "mount_euler_order"});
    s.bone = bone_of(r, "bone", *b);
    s.R_BS = rotation(r, "mount_euler");
    b->sensors.push_back(s);
  }
}

HandModel ConfigReader::read(const std::string& text) {
  const toml::table t = core::parse_toml_text(text, source_);
  core::TomlReader root = reader(t, "top level");
  root.expect_keys({"model", "shape", "bone", "marker", "sensor"});
  HandModelBuilder b;
  b.config_text = text;
  read_model(root, &b);
  read_shape(root, &b);
  read_bones(root, &b);
  read_markers(root, &b);
  read_sensors(root, &b);
  if (b.markers.empty()) throw core::InputError(root.where(), "[[marker]]: the model needs at least one [[marker]]");
  return b.build();
}

}  // namespace

HandModel HandModel::parse(const std::string& toml_text, const std::string& source) {
  return ConfigReader(source).read(toml_text);
}

HandModel HandModel::load(const std::string& path) {
  return parse(core::read_text_file(path), path);
}

}  // namespace fingertrack::hand
