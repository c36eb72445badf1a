// Printing of library summaries as tables on stdout.
#pragma once

#include <ostream>
#include <string>

#include "data/synthesize_dataset.h"
#include "train/trainer.h"

namespace mp::cli {

void print_synth_summary(const data::SynthSummary& summary, std::ostream& out);
// Per-dataset table: sequences, frames, minutes, fps, sensors, translation, contact ratio.
void print_dataset_summary(const std::string& path, std::ostream& out);
// Per-module table (epochs, best epoch and loss, samples/s, time) and the files written.
void print_train_summary(const train::TrainSummary& summary, std::ostream& out);

}  // namespace mp::cli
