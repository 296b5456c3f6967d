// The bone correspondence of retargeting (model bone <- source joint), see retarget.h.
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/toml_reader.h"
#include "fingertrack/sim/retarget.h"

namespace fingertrack::sim {

BoneCorrespondence parse_bone_correspondence(const std::string& toml_text, const std::string& source) {
  const toml::table root = core::parse_toml_text(toml_text, source);
  core::TomlReader r(root, source, "");
  BoneCorrespondence c;
  c.source = source;
  c.hand = r.get_string("hand", "");
  if (!c.hand.empty() && c.hand != "left" && c.hand != "right")
    r.fail("hand", "must be \"left\" or \"right\" (the source skeleton's chirality), not '" + c.hand + "'");
  const toml::table* bones = r.table("bones");
  r.finish();
  if (!bones || bones->empty()) throw core::InputError(source, "no [bones] table (model bone = \"source joint\")");
  core::TomlReader br(*bones, source, "bones");
  for (auto&& [k, v] : *bones) {
    const std::string key(k.str());
    const std::string joint = br.get_string(key, "");
    if (joint.empty()) br.fail(key, "must name a source joint");
    c.bones[key] = joint;
  }
  br.finish();
  return c;
}

BoneCorrespondence load_bone_correspondence(const std::string& path) {
  return parse_bone_correspondence(core::read_text_file(path), path);
}

BoneCorrespondence same_name_correspondence(const hand::HandModel& model, const hand::HandModel& source_model) {
  BoneCorrespondence c;
  c.source = "same bone names as the source model '" + source_model.name() + "'";
  for (const hand::BoneSpec& b : model.bones())
    if (source_model.bone_index(b.name) >= 0) c.bones[b.name] = b.name;
  return c;
}

}  // namespace fingertrack::sim
