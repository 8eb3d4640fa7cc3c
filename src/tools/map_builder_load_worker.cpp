// map_builder_load_worker: loads one model or scene for a map_builder process, in a process of its
// own with limits, and hands the result back (include/map_builder/loaders/load_worker.h). Started
// by map_builder only: the request comes on standard input, the reply goes to standard output.

#include "map_builder/loaders/load_worker.h"

int main(int argc, char** argv)
{
  return map_builder::core::runLoadWorker(argc, argv);
}
