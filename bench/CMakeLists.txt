# The accuracy evaluation on real data (see docs/ACCURACY.md).
add_executable(facewarp_accuracy accuracy.cpp)
target_link_libraries(facewarp_accuracy PRIVATE facewarp_app Eigen3::Eigen)
facewarp_warnings(facewarp_accuracy)

# GPU against CPU deformation per frame (see docs/PERFORMANCE.md).
add_executable(facewarp_gpu_bench gpu_frame.cpp)
target_link_libraries(facewarp_gpu_bench PRIVATE facewarp_app facewarp_gpu nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(facewarp_gpu_bench PRIVATE FACEWARP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
facewarp_warnings(facewarp_gpu_bench)

# A contact sheet of a scene's retargeted take (docs/MOCAP.md).
add_executable(facewarp_mocap_contact_sheet mocap_contact_sheet.cpp)
target_link_libraries(facewarp_mocap_contact_sheet PRIVATE facewarp_app opencv::core opencv::imgproc opencv::imgcodecs)
facewarp_warnings(facewarp_mocap_contact_sheet)

# Read speed and peak memory of the C3D reader on a large synthetic take (docs/PERFORMANCE.md).
add_executable(facewarp_c3d_read c3d_read.cpp)
target_link_libraries(facewarp_c3d_read PRIVATE facewarp_geometry)
facewarp_warnings(facewarp_c3d_read)

# Fit time and memory of the wrinkle model on a 2048² map (docs/PERFORMANCE.md).
add_executable(facewarp_wrinkle_fit wrinkle_fit.cpp)
target_link_libraries(facewarp_wrinkle_fit PRIVATE facewarp_geometry fmt::fmt)
facewarp_warnings(facewarp_wrinkle_fit)

# The cost of one step of a marker drag in the studio (docs/PERFORMANCE.md).
add_executable(facewarp_studio_drag studio_drag.cpp)
target_link_libraries(facewarp_studio_drag PRIVATE facewarp_app nlohmann_json::nlohmann_json fmt::fmt)
facewarp_warnings(facewarp_studio_drag)

# The cost of strain and of the wrinkle model's fragment shader, on and off in one run (docs/PERFORMANCE.md).
add_executable(facewarp_wrinkle_bench wrinkle_shading.cpp)
target_link_libraries(facewarp_wrinkle_bench PRIVATE facewarp_app facewarp_gpu nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(facewarp_wrinkle_bench PRIVATE FACEWARP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
facewarp_warnings(facewarp_wrinkle_bench)

# How the mesh's pieces follow real expressions, with and without the scene's piece motions (docs/ACCURACY.md).
add_executable(facewarp_piece_accuracy piece_accuracy.cpp)
target_link_libraries(facewarp_piece_accuracy PRIVATE facewarp_app)
facewarp_warnings(facewarp_piece_accuracy)

# How example shapes help on expressions left out and on mixtures (docs/ACCURACY.md).
add_executable(facewarp_example_accuracy example_accuracy.cpp)
target_link_libraries(facewarp_example_accuracy PRIVATE facewarp_app)
facewarp_warnings(facewarp_example_accuracy)
