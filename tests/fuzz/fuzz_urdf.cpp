// libFuzzer target: the URDF reader (urdfdom + loopsim's extension tags), the model builder and
// `check`'s mobility analysis (assembly, rank) on arbitrary bytes. Bad input must end in an
// InputError (a one-line FILE:LINE message); anything else — a crash, a sanitizer report, another
// exception, a hang past libFuzzer's -timeout — is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/error.hpp"
#include "model/model_builder.hpp"
#include "parse/urdf.hpp"
#include "solver/mobility.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    loopsim::Diagnostics d;
    const loopsim::RobotSpec spec = loopsim::parse_urdf_string(xml, "fuzz.urdf", "/nonexistent-fuzz-dir", {}, d);
    const loopsim::Model model = loopsim::build_model(spec, d);
    // Small models only: the analysis is linear in size, but a 1 kB input can describe a model
    // whose assembly a fuzzer should not spend its time on.
    // An assembly that cannot close runs its full budget (500 damped steps, 8 restarts: 1.3 s
    // under the sanitizers, most of this target's time); 60 steps and 1 restart reach the same
    // code, restart included, in a tenth of it.
    loopsim::MobilityOptions options;
    options.assembly.max_iterations = 60;
    options.assembly.max_restarts = 1;
    if (model.nb() <= 64) (void)loopsim::analyze_mobility(model, options);
  } catch (const loopsim::InputError&) {
  }
  return 0;
}
