# `fingertrack track` as a library: a recording replayed through the runtime Tracker, and its
# results as BVH / session. Its own library so that eval (which shows replays) and the CLI
# share it without `track` depending on eval.
ft_add_library(replay DEPS fingertrack::runtime fingertrack::io fingertrack::occlusion)
