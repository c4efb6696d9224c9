#pragma once
// Subcommands of `armorflow` that live in their own source files: each add* function declares
// its options on the app and returns the command and what to run when it was parsed. main.cpp
// only lists them (keeps the shared main.cpp edit small).
#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace armorflow::app {

struct Subcommand {
  CLI::App* command = nullptr;
  std::function<int()> run;  // may throw armorflow::Error (main maps it to the exit code)
};

Subcommand addMeasuredCommand(CLI::App& app);   // measured import | check | extract | compare
Subcommand addCalibrateCommand(CLI::App& app);  // calibrate CONFIG --measured FILE --key ...
Subcommand addSynthCommand(CLI::App& app);      // synth CONFIG --effect KEY --magnitude X ...
Subcommand addDiagnoseCommand(CLI::App& app);   // diagnose CONFIG --measured FILE --out DIR

// The running executable (/proc/self/exe), to launch `armorflow run` for model evaluations.
std::string selfExecutable();

}  // namespace armorflow::app
