// MuJoCo's functions from the libmujoco the `mujoco` Python module has loaded (dlopen of that
// file with RTLD_NOLOAD returns the loaded library; dlsym finds the function): one MuJoCo in
// the process, and no link against a second copy.
#pragma once

#include <dlfcn.h>
#include <mujoco/mujoco.h>

#include <stdexcept>
#include <string>

namespace biped {

using MjCall = void (*)(const mjModel *, mjData *);

inline void *loaded_mujoco(const std::string &path) {
  void *library = dlopen(path.c_str(), RTLD_NOW | RTLD_NOLOAD);
  if (library == nullptr) {
    throw std::runtime_error("libmujoco is not loaded from " + path + " (import mujoco first)");
  }
  return library;
}

inline MjCall mj_function(void *library, const char *name, const std::string &path) {
  void *found = dlsym(library, name);
  if (found == nullptr) throw std::runtime_error(std::string("no ") + name + " in " + path);
  return reinterpret_cast<MjCall>(found);
}

}  // namespace biped
