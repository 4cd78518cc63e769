// JSON mappings of the mu network: the named distributions file, the versioned weights file,
// the ensemble file and the data-set files, one header each; this one includes the four.
#pragma once

#include "mergemu/config/dataset_io.hpp"
#include "mergemu/config/distributions_json.hpp"
#include "mergemu/config/network_set.hpp"
#include "mergemu/config/weights_file.hpp"
