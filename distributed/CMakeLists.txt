# The ranks of a distributed run: MPI where the build has it, one rank otherwise.
ngdf_add_library(ngdf_distributed
  SOURCES communicator.cc
  PUBLIC_DEPS ngdf_core
  PRIVATE_DEPS ngdf_mpi)
if(NGDF_HAVE_MPI)
  set_source_files_properties(communicator.cc PROPERTIES COMPILE_DEFINITIONS NGDF_HAVE_MPI=1)
endif()
