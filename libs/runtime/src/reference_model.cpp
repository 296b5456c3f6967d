#include "fingertrack/runtime/reference_model.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "fingertrack/hand/hand_model.h"

namespace fingertrack::runtime {
namespace {

class BinReader {
 public:
  BinReader(std::string data, std::string path) : data_(std::move(data)), path_(std::move(path)) {}
  int32_t i32(const std::string& what) {
    need(4, what);
    int32_t v;
    std::memcpy(&v, data_.data() + pos_, 4);  // the files are little-endian, like x86
    pos_ += 4;
    return v;
  }
  void floats(float* out, size_t n, const std::string& what) {
    need(4 * n, what);
    std::memcpy(out, data_.data() + pos_, 4 * n);
    pos_ += 4 * n;
  }
  size_t remaining() const { return data_.size() - pos_; }
  size_t pos() const { return pos_; }

 private:
  void need(size_t n, const std::string& what) {
    FT_CHECK_INPUT(data_.size() - pos_ >= n, path_, "file ends at byte ", data_.size(),
                   " while reading ", what, " (truncated or not a reference model file)");
  }
  std::string data_, path_;
  size_t pos_ = 0;
};

}  // namespace

Mlp read_reference_mlp(const std::string& path) {
  BinReader r(core::read_text_file(path), path);
  const int32_t n_layers = r.i32("the layer count");
  FT_CHECK_INPUT(n_layers >= 1 && n_layers <= 64, path, "layer count ", n_layers,
                 " is not plausible (expected 1..64)");
  Mlp net;
  for (int32_t i = 0; i < n_layers; ++i) {
    const std::string L = "layer " + std::to_string(i);
    const int32_t type = r.i32(L + " type");
    FT_CHECK_INPUT(type == 0, path, L, " has type ", type, ", only 0 (Dense) is supported");
    const int32_t act = r.i32(L + " activation");
    FT_CHECK_INPUT(act == 0 || act == 1, path, L, " has activation ", act,
                   ", expected 0 (relu) or 1 (linear)");
    const int32_t in = r.i32(L + " weight rows"), out = r.i32(L + " weight cols");
    FT_CHECK_INPUT(in > 0 && out > 0 && in <= 100000 && out <= 100000, path, L,
                   " weight shape [", in, ", ", out, "] is not plausible");
    if (!net.layers.empty())
      FT_CHECK_INPUT(in == net.outputs(), path, L, " takes ", in, " inputs but layer ", i - 1,
                     " gives ", net.outputs());
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> W_io(in, out);
    r.floats(W_io.data(), size_t(in) * size_t(out), L + " weights");
    const int32_t nb = r.i32(L + " bias size");
    FT_CHECK_INPUT(nb == out, path, L, " bias has ", nb, " values, expected ", out);
    DenseLayer l;
    l.W = W_io.transpose();  // stored inputs x outputs; DenseLayer is out x in
    l.b.resize(out);
    r.floats(l.b.data(), size_t(out), L + " bias");
    l.activation = act == 0 ? Activation::kRelu : Activation::kLinear;
    FT_CHECK_INPUT(l.W.allFinite() && l.b.allFinite(), path, L, " has non-finite values");
    net.layers.push_back(std::move(l));
  }
  FT_CHECK_INPUT(r.remaining() == 0, path, r.remaining(), " unexpected bytes after the last layer");
  return net;
}

ReferenceTemplate read_reference_template(const std::string& path) {
  std::istringstream in(core::read_text_file(path));
  std::string line;
  FT_CHECK_INPUT(std::getline(in, line), path, "empty file, expected a header line");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  auto split = [](const std::string& s) {
    std::vector<std::string> f;
    std::stringstream ss(s);
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    if (!s.empty() && s.back() == ',') f.push_back("");
    return f;
  };
  const std::vector<std::string> header = split(line);
  auto col = [&](const std::string& name) {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return int(i);
    throw core::InputError(path + ":1", "no column '" + name + "' in the header");
  };
  const int c_name = col("marker"), c_x = col("marker.pos.x"), c_y = col("marker.pos.y"),
            c_z = col("marker.pos.z"), c_align = col("alignment");
  ReferenceTemplate t;
  std::vector<Eigen::Vector3f> pos;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_no);
    const std::vector<std::string> f = split(line);
    FT_CHECK_INPUT(f.size() == header.size(), where, f.size(), " fields, the header has ",
                   header.size());
    Eigen::Vector3f p;
    const int cols[3] = {c_x, c_y, c_z};
    for (int k = 0; k < 3; ++k) {
      char* end = nullptr;
      p[k] = std::strtof(f[cols[k]].c_str(), &end);
      FT_CHECK_INPUT(end && *end == '\0' && !f[cols[k]].empty() && std::isfinite(p[k]), where,
                     "column ", header[cols[k]], " is '", f[cols[k]], "', expected a number");
    }
    FT_CHECK_INPUT(f[c_align] == "0" || f[c_align] == "1", where, "alignment is '", f[c_align],
                   "', expected 0 or 1");
    FT_CHECK_INPUT(!f[c_name].empty(), where, "empty marker name");
    if (f[c_align] == "1") t.alignment_markers.push_back(int(t.marker_names.size()));
    t.marker_names.push_back(f[c_name]);
    pos.push_back(p);
  }
  FT_CHECK_INPUT(pos.size() >= 3, path, "lists ", pos.size(), " markers, need at least 3");
  FT_CHECK_INPUT(t.alignment_markers.size() >= 3, path, "marks ", t.alignment_markers.size(),
                 " alignment markers, need at least 3");
  t.p_H.resize(3, Eigen::Index(pos.size()));
  for (size_t i = 0; i < pos.size(); ++i) t.p_H.col(Eigen::Index(i)) = pos[i];
  return t;
}

std::vector<std::string> reference_joint_names() {
  std::vector<std::string> names;
  for (const char* finger : {"index", "middle", "pinky", "ring"}) {
    const std::string f = finger;
    for (const char* a : {".x", ".y", ".z"}) names.push_back(f + "1" + a);
    names.push_back(f + "2.y");
    names.push_back(f + "3.y");
  }
  for (const char* a : {"thumb1.x", "thumb1.y", "thumb1.z", "thumb2.x", "thumb2.y", "thumb3.x"})
    names.push_back(a);
  return names;
}

ModelBundle load_reference_model(const std::string& dir, const std::string& hand_model_text,
                                 const std::string& hand_model_source) {
  ModelBundle b;
  const ReferenceTemplate t = read_reference_template(dir + "/hand.csv");
  // The reference glove is a left-hand glove, but hand.csv is in Unity's left-handed
  // coordinates; read right-handed, as here, it is a right hand (configs/hand/pavllo2018.toml).
  b.hand = "right";
  b.marker_names = t.marker_names;
  b.template_H = t.p_H;
  b.alignment_markers = t.alignment_markers;
  b.joint_names = reference_joint_names();
  b.marker_net = read_reference_mlp(dir + "/marker_model.bin");
  b.joint_net = read_reference_mlp(dir + "/joint_model.bin");
  // Handedness: the authors' angles are Unity's (a left-handed world), ours are right-handed,
  // with hand.csv's coordinates taken as they are. Reading left-handed coordinates as
  // right-handed mirrors one axis (x), and a mirror keeps a rotation about x but negates
  // rotations about y and z (M R_a(t) M = R_Ma(-t)). Folded into the last layer so the bundle
  // outputs our convention. Measured on a simulated test session (S4, 10,800 frames): 55.5 deg
  // joint RMSE as is, 16.8 deg converted; finger flexion (y) correlated -0.88 before.
  {
    DenseLayer& last = b.joint_net.layers.back();
    const std::vector<std::string> names = reference_joint_names();
    for (int k = 0; k < int(names.size()) && k < int(last.W.rows()); ++k) {
      const char axis = names[size_t(k)].back();
      if (axis == 'y' || axis == 'z') {
        last.W.row(k) *= -1.0f;
        last.b[k] *= -1.0f;
      }
    }
  }
  // The joint model outputs angle / 180 degrees = angle / pi radians.
  b.joint_norm.output_std = Eigen::VectorXf::Constant(b.joint_net.outputs(), float(core::kPi));
  b.dataset = "pavllo2018 pretrained (PhaseSpace + Perception Neuron; "
              "dariopavllo/robust-finger-tracking 39a7ace)";
  b.train_config =
      "# Reference training (not fingertrack): Adam lr 1e-3, batch 32, MSE, lr halved after 5\n"
      "# epochs without improvement, early stop after 11; marker model occlusion augmentation\n"
      "# {1: 0.70, 2: 0.17, 3: 0.08, 4: 0.05} markers; joint model dropout 0.1.\n";
  b.created_by = "fingertrack reference conversion of " + dir;
  if (!hand_model_text.empty()) {
    const hand::HandModel hand = hand::HandModel::parse(hand_model_text, hand_model_source);
    FT_CHECK_INPUT(hand.marker_names() == b.marker_names, hand_model_source,
                   "the hand model's markers differ from hand.csv (names or order)");
    FT_CHECK_INPUT(hand.joint_names() == b.joint_names, hand_model_source,
                   "the hand model's joint angles differ from the reference joint model's "
                   "outputs (names or order)");
    FT_CHECK_INPUT(hand.hand_side() == b.hand, hand_model_source, "hand model is a ",
                   hand.hand_side(), " hand, the reference template (hand.csv read in right-handed "
                   "coordinates) is a right hand");
    b.hand_model = hand_model_text;
  }
  b.validate(dir);
  return b;
}

}  // namespace fingertrack::runtime
