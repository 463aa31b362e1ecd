// Placeholder: the ITK reader lands in the image I/O change.
#include "hord/image_io.hpp"
