# The accuracy evaluation on real data (see docs/ACCURACY.md).
add_executable(facewarp_accuracy accuracy.cpp)
target_link_libraries(facewarp_accuracy PRIVATE facewarp_app)
facewarp_warnings(facewarp_accuracy)
