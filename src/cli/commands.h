// Entry points of the subcommands, one file each under src/cli/.
#pragma once

namespace mp::cli {

int run_motions(int argc, char** argv);
int run_synth(int argc, char** argv);
int run_inspect(int argc, char** argv);
int run_body(int argc, char** argv);
int run_bench(int argc, char** argv);
int run_demo(int argc, char** argv);

}  // namespace mp::cli
