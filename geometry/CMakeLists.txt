add_library(facewarp_geometry
  mesh.cpp
  symmetry.cpp
  template_fit.cpp
  marker_matching.cpp
  region_fade.cpp
  file_io.cpp
  axes.cpp
  mesh_io.cpp
  bvh.cpp
  projection.cpp
  control_topology.cpp
  control_surface.cpp
  binding.cpp
  medial_surface.cpp
  bids_deformer.cpp
  rigid_transform.cpp
  trc.cpp
  c3d.cpp
  mocap_csv.cpp
  take_formats.cpp
  gap_fill.cpp
  head_stabilisation.cpp
  retarget.cpp
  rbf_deformer.cpp
  shell_deformer.cpp
  sparse_cholesky.cpp
  piece_motions.cpp
  example_shapes.cpp
  mesh_deformer.cpp
  parallel.cpp
  procedural_head.cpp
  strain.cpp
  texture_space.cpp
  photometric_stereo.cpp
  wrinkle_model.cpp
  mesh_setup.cpp
  openings.cpp
)
target_include_directories(facewarp_geometry PUBLIC ${PROJECT_SOURCE_DIR})
# CHOLMOD (Debian's SuiteSparse 5 has no CMake package): the sparse Cholesky factors of the thin shell and
# the pieces that follow it.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
target_include_directories(facewarp_geometry PRIVATE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(facewarp_geometry
  PUBLIC glm::glm fmt::fmt Threads::Threads
  PRIVATE OpenMeshCore CGAL::CGAL Eigen3::Eigen ZLIB::ZLIB ${CHOLMOD_LIBRARY})
facewarp_warnings(facewarp_geometry)
