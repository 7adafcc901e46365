#pragma once

#include <string>

namespace trinocular_nbv
{

/// @brief True when basename holds only [A-Za-z0-9_./-], is not empty, has no ".." and no trailing '/':
/// map files are named by users and services, and such names never reach a shell or leave their folder.
bool isSafeMapBasename(const std::string& basename);

/**
 * @brief Writes contents to a temporary file next to path, flushes it to disk and renames it over path,
 * so that a reader (or a crash) sees either the old file or the new one, never a part.
 * @return false with a reason in error (may be null)
 */
bool writeFileAtomically(const std::string& path, const std::string& contents, std::string* error);

}  // namespace trinocular_nbv
