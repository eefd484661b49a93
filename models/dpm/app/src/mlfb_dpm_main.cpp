// mlfb-dpm: the discrete particle model.
//   mlfb-dpm run SCENE.toml --out DIR [--set key=value ...] [--force] [--restart CHECKPOINT]
//   mlfb-dpm schema [--markdown]
//   mlfb-dpm --worker                       worker of a campaign job (model name "dpm")
// Both call mlfb::dpm::simulate on a scene validated by the same schema.
#include <iostream>
#include <string>

#include "mlfb/core/error.hpp"
#include "mlfb/coupler/worker.hpp"
#include "mlfb/dpm/program.hpp"
#include "mlfb/version.hpp"

namespace {

using mlfb::Json;

/// Applies a campaign key "a.b.0.c" (numeric parts index arrays of tables) to the scene JSON.
void apply_dotted(Json& scene, const std::string& key, const Json& value) {
  Json* node = &scene;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    const bool index = !part.empty() && part.find_first_not_of("0123456789") == std::string::npos;
    if (dot == std::string::npos) {
      if (index) {
        MLFB_CHECK(node->is_array() && std::stoul(part) < node->size(), "campaign key '{}': no element {}",
                   key, part);
        (*node)[std::stoul(part)] = value;
      } else {
        (*node)[part] = value;
      }
      return;
    }
    if (index) {
      MLFB_CHECK(node->is_array() && std::stoul(part) < node->size(), "campaign key '{}': no element {}", key,
                 part);
      node = &(*node)[std::stoul(part)];
    } else {
      node = &(*node)[part];
    }
    start = dot + 1;
  }
}

/// TOML text of a nested scene: scalars and arrays of values as `key = value`, objects as [table],
/// arrays of objects as [[table]] (so the scene schema sees arrays of tables as in a scene file).
void to_toml(const Json& j, const std::string& path, std::string& out) {
  for (const auto& [k, v] : j.items()) {
    const bool table_array = v.is_array() && !v.empty() && v[0].is_object();
    if (!v.is_object() && !table_array) out += "\"" + k + "\" = " + v.dump() + "\n";
  }
  for (const auto& [k, v] : j.items()) {
    const std::string p = path.empty() ? "\"" + k + "\"" : path + ".\"" + k + "\"";
    if (v.is_object()) {
      out += "[" + p + "]\n";
      to_toml(v, p, out);
    } else if (v.is_array() && !v.empty() && v[0].is_object()) {
      for (const auto& e : v) {
        out += "[[" + p + "]]\n";
        to_toml(e, p, out);
      }
    }
  }
}

mlfb::coupler::TaskOutput run_task(const mlfb::coupler::TaskSpec& t, mlfb::coupler::TaskContext& ctx) {
  Json scene = Json::object();
  for (const auto& [k, v] : t.scene.items())
    if (k.find('.') == std::string::npos) scene[k] = v;
  for (const auto& [k, v] : t.scene.items())
    if (k.find('.') != std::string::npos) apply_dotted(scene, k, v);
  scene["seed"] = static_cast<std::int64_t>(t.seed % 1000000007ULL);
  const std::string name = "task " + t.key.substr(0, 12);
  std::string toml_text;
  to_toml(scene, "", toml_text);
  static const mlfb::Schema schema = mlfb::program_schema(mlfb::dpm::dpm_program());
  const mlfb::Scene s = mlfb::Scene::parse(schema, toml_text, name);
  mlfb::dpm::SimulationIo io;
  io.progress = [&](double f) { ctx.progress(f); };
  io.time_limit_s = t.time_limit_s;
  mlfb::coupler::TaskOutput out;
  out.observables = mlfb::dpm::simulate(s, io);
  // Flatten the u_mf block so that fit stages can use it as a scalar observable.
  if (out.observables.contains("u_mf"))
    for (const auto& [k, v] : out.observables["u_mf"].items())
      if (v.is_number()) out.observables[k] = v;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (mlfb::coupler::is_worker_invocation(argc, argv)) {
    mlfb::coupler::WorkerModel model{"dpm", run_task, [](const std::exception& e) {
                                       return dynamic_cast<const mlfb::dpm::TimeLimitError*>(&e) != nullptr;
                                     }};
    try {
      return mlfb::coupler::worker_main(model, argc, argv);
    } catch (const std::exception& e) {
      std::cerr << "mlfb-dpm worker: error: " << e.what() << "\n";
      return mlfb::exit_code(e);
    }
  }
  return mlfb::run_model_program(argc, argv, mlfb::dpm::dpm_program());
}
