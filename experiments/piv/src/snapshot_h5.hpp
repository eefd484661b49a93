#pragma once
// The two pieces of the DPM snapshot schema (docs/piv.md) that core's mlfb/core/h5.hpp cannot express:
// array-valued attributes (domain_min, domain_max: 3 x float64) and int32 datasets (species). Internal
// to libmlfb_piv; everything else goes through mlfb::h5.
#include <string>
#include <vector>

#include "mlfb/piv/render.hpp"

namespace mlfb::piv::detail {

/// Reads the float64 array attribute `name` of object `object` (e.g. "/snapshots/12") of HDF5 file
/// `file`; InputError naming the file, object and attribute when it is missing or not numeric.
std::vector<double> read_attr_array(const std::string& file, const std::string& object,
                                    const std::string& name);

/// Writes snapshots in the schema of docs/piv.md (temporary file, renamed when complete; object time
/// tracking off so the same snapshots give identical bytes).
void write_snapshot_file(const std::string& path, const std::vector<ParticleSnapshot>& snapshots);

}  // namespace mlfb::piv::detail
