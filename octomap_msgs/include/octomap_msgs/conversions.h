#pragma once
// Serialisation between octomap trees and octomap_msgs/Octomap, with the same functions and
// the same byte format as the official octomap_msgs/conversions.h, so code written against
// either compiles and interoperates unchanged.

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>
#include <octomap_msgs/Octomap.h>

#include <sstream>
#include <string>
#include <vector>

namespace octomap_msgs
{
namespace detail
{
inline void bytesToMsg(const std::string& bytes, std::vector<int8_t>& data)
{
  data.assign(bytes.begin(), bytes.end());
}

inline void msgToStream(const std::vector<int8_t>& data, std::stringstream& stream)
{
  if (!data.empty())
    stream.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
}
}  // namespace detail

/// Reads a tree of any registered class from a full (.ot style) message; nullptr on failure.
inline octomap::AbstractOcTree* fullMsgToMap(const Octomap& msg)
{
  octomap::AbstractOcTree* tree = octomap::AbstractOcTree::createTree(msg.id, msg.resolution);
  if (!tree)
    return nullptr;
  std::stringstream stream;
  detail::msgToStream(msg.data, stream);
  tree->readData(stream);
  return tree;
}

/// Reads an OcTree (or ColorOcTree as OcTree) from a binary (.bt style) message; nullptr on failure.
inline octomap::AbstractOcTree* binaryMsgToMap(const Octomap& msg)
{
  if (!msg.binary)
    return nullptr;
  std::stringstream stream;
  detail::msgToStream(msg.data, stream);
  if (msg.id == "OcTree" || msg.id == "ColorOcTree")
  {
    octomap::OcTree* tree = new octomap::OcTree(msg.resolution);
    tree->readBinaryData(stream);
    return tree;
  }
  return nullptr;
}

/// Either of the above, by the message's `binary` flag.
inline octomap::AbstractOcTree* msgToMap(const Octomap& msg)
{
  return msg.binary ? binaryMsgToMap(msg) : fullMsgToMap(msg);
}

template <class OctomapT>
inline bool binaryMapToMsgData(const OctomapT& octomap, std::vector<int8_t>& data)
{
  // Only the data part: the message fields replace the .bt file header.
  std::stringstream stream;
  if (!octomap.writeBinaryData(stream))
    return false;
  detail::bytesToMsg(stream.str(), data);
  return true;
}

template <class OctomapT>
inline bool fullMapToMsgData(const OctomapT& octomap, std::vector<int8_t>& data)
{
  std::stringstream stream;
  if (!octomap.writeData(stream))
    return false;  // the stream state after the write is the only failure signal octomap gives
  detail::bytesToMsg(stream.str(), data);
  return true;
}

/// Fills a binary (free/occupied only) message; header is left to the caller.
template <class OctomapT>
inline bool binaryMapToMsg(const OctomapT& octomap, Octomap& msg)
{
  msg.resolution = octomap.getResolution();
  msg.id = octomap.getTreeType();
  msg.binary = true;
  return binaryMapToMsgData(octomap, msg.data);
}

/// Fills a full (occupancy values) message; header is left to the caller.
template <class OctomapT>
inline bool fullMapToMsg(const OctomapT& octomap, Octomap& msg)
{
  msg.resolution = octomap.getResolution();
  msg.id = octomap.getTreeType();
  msg.binary = false;
  return fullMapToMsgData(octomap, msg.data);
}

}  // namespace octomap_msgs
