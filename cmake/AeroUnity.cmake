# Unity builds of the project's libraries and of the larger test executables. A cold build is dominated by Eigen: its headers are
# parsed, and its decompositions (EigenSolver, RealSchur, Householder, PartialPivLU) instantiated
# and compiled, in every source that uses them. Compiling several sources as one translation unit
# does that once per unit (measured on aero_core, release: 182 s of CPU as 20 units, 97 s as one).
#
# AERO_UNITY_BUILD=OFF compiles each source alone: it checks that every source includes what it
# uses, and rebuilds less after an edit to one source (a unit recompiles all of its sources).
option(AERO_UNITY_BUILD "Compile the libraries and test executables as unity translation units (faster cold builds)" ON)

# aero_unity_build(<target> <batch size>): <target>'s sources as units of <batch size> sources, in
# the order the target lists them. Names at namespace scope in a source's anonymous namespace must
# therefore be unique across the target (helpers shared by several sources live in
# <folder>/src/source_helpers.hpp).
function(aero_unity_build target batch_size)
  if(AERO_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${batch_size})
  endif()
endfunction()
