// `fingertrack stream`: play recorded sessions over OSC / UDP as a capture system would send
// them (the input of `track --listen`), for tests and demos. The work is stream/sender.h.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "fingertrack/stream/sender.h"
#include "import_options_cli.h"

namespace fingertrack::cli {

void add_stream_command(CLI::App& app) {
  struct Command {
    std::vector<std::string> sessions;
    stream::StreamOptions options;
  };
  auto cmd = std::make_shared<Command>();
  CLI::App* sub = app.add_subcommand(
      "stream", "Send sessions' or marker recordings' markers over OSC / UDP as a capture system would (docs/streaming.md)");
  sub->add_option("sessions", cmd->sessions,
                  "Session .h5 files or marker recordings (.c3d / .tsv / .csv, with --hand), one per hand (two: "
                  "left and right)")
      ->required()
      ->expected(1, 2)
      ->check(CLI::ExistingFile);
  sub->add_option("--to", cmd->options.to_url, "Listener address, osc.udp://HOST:PORT")->required();
  sub->add_option("--speed", cmd->options.speed, "Playback speed, 1 = the recorded rate")->capture_default_str();
  sub->add_flag("--as-fast-as-possible", cmd->options.as_fast_as_possible, "No pacing: send every frame at once");
  sub->add_flag("--binary", cmd->options.binary, "Send the binary packet form instead of OSC");
  sub->add_option("--hand", cmd->options.hands,
                  "Hand of each session, in order (left / right, comma-separated for two; default: each "
                  "session's own)")
      ->delimiter(',');
  sub->add_option("--drop", cmd->options.drop_p, "Fault injection: probability a frame is not sent");
  sub->add_option("--reorder", cmd->options.reorder_p,
                  "Fault injection: probability a frame is sent after the next one of its hand");
  sub->add_option("--duplicate", cmd->options.duplicate_p, "Fault injection: probability a frame is sent twice");
  sub->add_option("--seed", cmd->options.seed, "Seed of the fault injection")->capture_default_str();
  add_import_options(sub, &cmd->options.mapping, &cmd->options.file);  // marker recordings only
  sub->add_option("--first-seq", cmd->options.first_seq, "Sequence number of each hand's first frame")
      ->capture_default_str();
  sub->callback([cmd] {
    const stream::StreamSummary s = stream::stream_session_files(cmd->sessions, cmd->options);
    std::printf("%s\n", s.line(cmd->options.to_url, int(cmd->sessions.size())).c_str());
  });
}

}  // namespace fingertrack::cli
