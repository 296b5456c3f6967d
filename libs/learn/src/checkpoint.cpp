// Checkpoint files: torch serialize archives, written to memory first and then atomically
// to disk. Keys avoid '.' (torch archives refuse it).
#include <ATen/CPUGeneratorImpl.h>

#include <cstdio>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "net_registry.h"

namespace fingertrack::learn::detail {

namespace {

constexpr int64_t kCheckpointVersion = 1;

void write_archive(torch::serialize::OutputArchive& archive, const std::string& path) {
  std::ostringstream os;
  archive.save_to(os);
  if (!os) throw core::InputError(path, "cannot serialize the checkpoint");
  try {
    core::write_text_file_atomic(path, os.str());
  } catch (const core::InputError& e) {
    throw core::InputError(path, std::string("checkpoint not written (") + e.what() +
                               "); the previous checkpoint is kept");
  }
}

torch::serialize::InputArchive read_archive(const std::string& path) {
  FT_CHECK_INPUT(core::path_exists(path), path, "checkpoint does not exist");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const c10::Error& e) {
    throw core::InputError(path, "not a fingertrack checkpoint (cannot read the torch archive)");
  }
  return archive;
}

c10::IValue read_value(torch::serialize::InputArchive& a, const std::string& key,
                       const std::string& path) {
  c10::IValue v;
  FT_CHECK_INPUT(a.try_read(key, v), path, "checkpoint has no '", key, "' entry");
  return v;
}

torch::Tensor read_tensor(torch::serialize::InputArchive& a, const std::string& key,
                          const std::string& path) {
  torch::Tensor t;
  FT_CHECK_INPUT(a.try_read(key, t, /*is_buffer=*/true), path, "checkpoint has no '", key,
                 "' tensor");
  return t.clone();
}

void write_meta(torch::serialize::OutputArchive& a, const CheckpointMeta& m, const NormTensors& n) {
  a.write("format_version", c10::IValue(kCheckpointVersion));
  a.write("kind", c10::IValue(std::string(to_string(m.kind))));
  a.write("inputs", c10::IValue(int64_t(m.spec.inputs)));
  a.write("outputs", c10::IValue(int64_t(m.spec.outputs)));
  a.write("hidden", c10::IValue(std::vector<int64_t>(m.spec.hidden.begin(), m.spec.hidden.end())));
  a.write("dropout", c10::IValue(m.spec.dropout));
  a.write("activation", c10::IValue(std::string(to_string(m.spec.activation))));
  a.write("mask_inputs", c10::IValue(m.marker_options.marker_input_mask));
  a.write("align_on_all_visible", c10::IValue(m.marker_options.align_on_all_visible));
  a.write("net_kind", c10::IValue(std::string(to_string(m.spec.kind()))));
  learn_net_ops(m.spec.kind()).save_spec(m.spec, a);
  a.write("time_inputs", c10::IValue(m.marker_options.time_since_seen_inputs));
  a.write("time_cap_s", c10::IValue(double(m.marker_options.time_since_seen_cap_s)));
  a.write("hold_inputs", c10::IValue(m.marker_options.hold_hidden_inputs));
  a.write("fingerprint", c10::IValue(m.fingerprint));
  a.write("config_toml", c10::IValue(m.config_toml));
  a.write("norm_enabled", c10::IValue(n.enabled));
  a.write("norm_in_mean", n.in_mean, true);
  a.write("norm_in_std", n.in_std, true);
  a.write("norm_out_mean", n.out_mean, true);
  a.write("norm_out_std", n.out_std, true);
}

struct ReadMeta {
  CheckpointMeta meta;
  NormTensors norm;
};

ReadMeta read_meta(torch::serialize::InputArchive& a, const std::string& path) {
  ReadMeta r;
  const int64_t version = read_value(a, "format_version", path).toInt();
  FT_CHECK_INPUT(version == kCheckpointVersion, path, "checkpoint format version ", version,
                 " is not supported (this build reads ", kCheckpointVersion, ")");
  r.meta.kind = parse_model_role(read_value(a, "kind", path).toStringRef(), path);
  r.meta.spec.inputs = int(read_value(a, "inputs", path).toInt());
  r.meta.spec.outputs = int(read_value(a, "outputs", path).toInt());
  for (int64_t h : read_value(a, "hidden", path).toIntVector()) r.meta.spec.hidden.push_back(int(h));
  r.meta.spec.dropout = read_value(a, "dropout", path).toDoubleVector();
  const std::string act = read_value(a, "activation", path).toStringRef();
  r.meta.spec.activation = runtime::parse_activation(act, path);
  r.meta.marker_options.marker_input_mask = read_value(a, "mask_inputs", path).toBool();
  r.meta.marker_options.align_on_all_visible = read_value(a, "align_on_all_visible", path).toBool();
  // Written since the network kinds (checkpoints before them hold MLPs without time inputs).
  c10::IValue v;
  const runtime::NetKind net_kind =
      a.try_read("net_kind", v) ? runtime::parse_net_kind(v.toStringRef(), path) : runtime::NetKind::kMlp;
  learn_net_ops(net_kind).load_spec(a, &r.meta.spec);
  if (a.try_read("time_inputs", v)) r.meta.marker_options.time_since_seen_inputs = v.toBool();
  if (a.try_read("time_cap_s", v)) r.meta.marker_options.time_since_seen_cap_s = float(v.toDouble());
  if (a.try_read("hold_inputs", v)) r.meta.marker_options.hold_hidden_inputs = v.toBool();
  r.meta.fingerprint = read_value(a, "fingerprint", path).toStringRef();
  r.meta.config_toml = read_value(a, "config_toml", path).toStringRef();
  r.norm.enabled = read_value(a, "norm_enabled", path).toBool();
  r.norm.in_mean = read_tensor(a, "norm_in_mean", path);
  r.norm.in_std = read_tensor(a, "norm_in_std", path);
  r.norm.out_mean = read_tensor(a, "norm_out_mean", path);
  r.norm.out_std = read_tensor(a, "norm_out_std", path);
  return r;
}

torch::serialize::OutputArchive model_archive(torch::nn::Module& net) {
  torch::serialize::OutputArchive a;
  net.save(a);
  return a;
}

void check_meta(const CheckpointMeta& saved, const CheckpointMeta& now, const std::string& path) {
  FT_CHECK_INPUT(saved.kind == now.kind, path, "checkpoint is a ", to_string(saved.kind),
                 " predictor, expected ", to_string(now.kind));
  FT_CHECK_INPUT(saved.spec.describe() == now.spec.describe() &&
                     saved.spec.dropout == now.spec.dropout &&
                     saved.spec.activation == now.spec.activation,
                 path, "checkpoint network ", saved.spec.describe(),
                 " differs from the configured one ", now.spec.describe(),
                 " (resume with the run's own config)");
  FT_CHECK_INPUT(saved.fingerprint == now.fingerprint, path,
                 "the dataset changed since this checkpoint was written (sessions, frames or "
                 "layout differ); resume needs the same dataset");
}

}  // namespace

std::string log_csv(ModelRole kind, const std::vector<EpochRecord>& log) {
  std::ostringstream os;
  os << "epoch,train_loss,val_loss,"
     << (kind == ModelRole::kMarker ? "val_rmse_m,val_rmse_cm" : "val_rmse_rad,val_rmse_deg")
     << ",lr,seconds\n";
  char buf[256];
  for (const EpochRecord& r : log) {
    std::snprintf(buf, sizeof buf, "%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.4f\n", r.epoch, r.train_loss,
                  r.val_loss, r.val_rmse, r.val_rmse_report, r.lr, r.seconds);
    os << buf;
  }
  return os.str();
}

void save_best_checkpoint(const std::string& path, torch::nn::Module& net, const NormTensors& norm,
                          const CheckpointMeta& meta, int epoch, double val_loss) {
  torch::serialize::OutputArchive a;
  write_meta(a, meta, norm);
  a.write("epoch", c10::IValue(int64_t(epoch)));
  a.write("val_loss", c10::IValue(val_loss));
  auto m = model_archive(net);
  a.write("model", m);
  write_archive(a, path);
}

void save_last_checkpoint(const std::string& path, torch::nn::Module& net, torch::optim::Adam& optimizer,
                          const NormTensors& norm, const CheckpointMeta& meta,
                          const TrainState& s, const Rng& rng, const at::Generator& dropout) {
  torch::serialize::OutputArchive a;
  write_meta(a, meta, norm);
  a.write("epoch", c10::IValue(int64_t(s.epoch)));
  a.write("val_loss", c10::IValue(s.log.empty() ? 0.0 : s.log.back().val_loss));
  auto m = model_archive(net);
  a.write("model", m);
  torch::serialize::OutputArchive opt;
  optimizer.save(opt);
  a.write("optimizer", opt);
  a.write("lr", c10::IValue(s.lr));
  a.write("best_val", c10::IValue(s.best_val));
  a.write("best_epoch", c10::IValue(int64_t(s.best_epoch)));
  a.write("plateau_best", c10::IValue(s.plateau_best));
  a.write("plateau_wait", c10::IValue(int64_t(s.plateau_wait)));
  a.write("early_stop_wait", c10::IValue(int64_t(s.early_stop_wait)));
  a.write("finished", c10::IValue(s.finished));
  a.write("stop_reason", c10::IValue(s.stop_reason));
  std::ostringstream rs;
  rs << rng;
  a.write("rng", c10::IValue(rs.str()));
  a.write("dropout_state", dropout.get_state(), true);
  torch::Tensor log = torch::zeros({int64_t(s.log.size()), 7}, torch::kDouble);
  auto L = log.accessor<double, 2>();
  for (size_t i = 0; i < s.log.size(); ++i) {
    const EpochRecord& r = s.log[i];
    const double row[7] = {double(r.epoch), r.train_loss, r.val_loss, r.val_rmse,
                           r.val_rmse_report, r.lr, r.seconds};
    for (int k = 0; k < 7; ++k) L[int64_t(i)][k] = row[k];
  }
  a.write("log", log, true);
  write_archive(a, path);
}

void load_last_checkpoint(const std::string& path, torch::nn::Module& net, torch::optim::Adam& optimizer,
                          NormTensors* norm, const CheckpointMeta& meta, TrainState* s, Rng* rng,
                          at::Generator* dropout) {
  auto a = read_archive(path);
  ReadMeta saved = read_meta(a, path);
  check_meta(saved.meta, meta, path);
  *norm = saved.norm;
  torch::serialize::InputArchive m;
  FT_CHECK_INPUT(a.try_read("model", m), path, "checkpoint has no model weights");
  net.load(m);
  torch::serialize::InputArchive opt;
  FT_CHECK_INPUT(a.try_read("optimizer", opt), path,
                 "checkpoint has no optimizer state (a best.pt cannot be resumed; use last.pt)");
  optimizer.load(opt);
  s->epoch = int(read_value(a, "epoch", path).toInt());
  s->lr = read_value(a, "lr", path).toDouble();
  s->best_val = read_value(a, "best_val", path).toDouble();
  s->best_epoch = int(read_value(a, "best_epoch", path).toInt());
  s->plateau_best = read_value(a, "plateau_best", path).toDouble();
  s->plateau_wait = int(read_value(a, "plateau_wait", path).toInt());
  s->early_stop_wait = int(read_value(a, "early_stop_wait", path).toInt());
  s->finished = read_value(a, "finished", path).toBool();
  s->stop_reason = read_value(a, "stop_reason", path).toStringRef();
  std::istringstream rs(read_value(a, "rng", path).toStringRef());
  rs >> *rng;
  FT_CHECK_INPUT(!rs.fail(), path, "checkpoint has a corrupt random generator state");
  dropout->set_state(read_tensor(a, "dropout_state", path));
  const torch::Tensor log = read_tensor(a, "log", path).to(torch::kDouble).contiguous();
  FT_CHECK_INPUT(log.dim() == 2 && log.size(1) == 7, path, "checkpoint log has the wrong shape");
  auto L = log.accessor<double, 2>();
  s->log.clear();
  for (int64_t i = 0; i < log.size(0); ++i) {
    EpochRecord r;
    r.epoch = int(L[i][0]);
    r.train_loss = L[i][1];
    r.val_loss = L[i][2];
    r.val_rmse = L[i][3];
    r.val_rmse_report = L[i][4];
    r.lr = L[i][5];
    r.seconds = L[i][6];
    s->log.push_back(r);
  }
}

void load_init_checkpoint(const std::string& path, const CheckpointMeta& meta, torch::nn::Module& net,
                          NormTensors* norm) {
  auto a = read_archive(path);
  ReadMeta saved = read_meta(a, path);
  FT_CHECK_INPUT(saved.meta.kind == meta.kind, path, "holds a ", to_string(saved.meta.kind),
                 " predictor, expected a ", to_string(meta.kind), " predictor");
  FT_CHECK_INPUT(saved.meta.spec.describe() == meta.spec.describe() &&
                     saved.meta.spec.activation == meta.spec.activation,
                 path, "fine-tuning needs the same network: the init run's ", to_string(meta.kind),
                 " network is ", saved.meta.spec.describe(), " ",
                 to_string(saved.meta.spec.activation), ", this config's ", meta.spec.describe(),
                 " ", to_string(meta.spec.activation), " (train with --config RUN/config.toml)");
  FT_CHECK_INPUT(saved.meta.marker_options.align_on_all_visible ==
                     meta.marker_options.align_on_all_visible,
                 path, "fine-tuning needs the same alignment: the init run has "
                 "marker.align_on_all_visible = ",
                 saved.meta.marker_options.align_on_all_visible ? "true" : "false");
  *norm = saved.norm;
  torch::serialize::InputArchive m;
  FT_CHECK_INPUT(a.try_read("model", m), path, "checkpoint has no model weights");
  net.load(m);
}

void load_checkpoint_weights(const std::string& path, const NetSpec& spec, torch::nn::Module& net,
                             NormTensors* norm) {
  auto a = read_archive(path);
  ReadMeta saved = read_meta(a, path);
  FT_CHECK_INPUT(saved.meta.spec.describe() == spec.describe(), path, "checkpoint network ",
                 saved.meta.spec.describe(), " differs from ", spec.describe());
  *norm = saved.norm;
  torch::serialize::InputArchive m;
  FT_CHECK_INPUT(a.try_read("model", m), path, "checkpoint has no model weights");
  net.load(m);
}

}  // namespace fingertrack::learn::detail

namespace fingertrack::learn {

ModelCheckpoint read_model_checkpoint(const std::string& path) {
  using namespace detail;
  auto a = read_archive(path);
  ReadMeta saved = read_meta(a, path);
  const std::shared_ptr<NetModuleImpl> net = make_net_module(saved.meta.spec, make_cpu_generator(0));
  torch::serialize::InputArchive m;
  FT_CHECK_INPUT(a.try_read("model", m), path, "checkpoint has no model weights");
  try {
    net->load(m);
  } catch (const c10::Error& e) {
    throw core::InputError(path, "checkpoint weights do not match its network " +
                               saved.meta.spec.describe());
  }
  ModelCheckpoint c;
  c.spec = saved.meta.spec;
  c.net = net->to_runtime();
  c.kind = saved.meta.kind;
  c.epoch = int(read_value(a, "epoch", path).toInt());
  c.val_loss = read_value(a, "val_loss", path).toDouble();
  c.norm = to_runtime_norm(saved.norm);
  c.marker_options = saved.meta.marker_options;
  c.dataset_fingerprint = saved.meta.fingerprint;
  c.config_toml = saved.meta.config_toml;
  return c;
}

}  // namespace fingertrack::learn
