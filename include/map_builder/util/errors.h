#pragma once

#include <stdexcept>
#include <string>

namespace map_builder::core
{
/// Base of every error the core throws. The message is complete and user-facing: it names the
/// file, field or value at fault and the reason, so the ROS layer can pass it on unchanged.
class MapBuilderError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// A grid request (doc/contract.md section 1) that is not valid; the message names the field and value.
class GridSpecError : public MapBuilderError
{
public:
  using MapBuilderError::MapBuilderError;
};

/// A model file that cannot be turned into triangles; the message names the file and the reason.
class ModelLoadError : public MapBuilderError
{
public:
  using MapBuilderError::MapBuilderError;
};

/// A probability archive that cannot be written or read; the message names the file and the fault.
class ArchiveError : public MapBuilderError
{
public:
  using MapBuilderError::MapBuilderError;
};

/// A configuration value (a ROS parameter or a command-line option) that is not valid.
class ParameterError : public MapBuilderError
{
public:
  using MapBuilderError::MapBuilderError;
};

/// A program that cannot be started (runSubprocess()); the message names the program and the reason.
class SubprocessError : public MapBuilderError
{
public:
  using MapBuilderError::MapBuilderError;
};

}  // namespace map_builder::core