#include <base/atomic_file.h>

#include <fstream>
#include <stdexcept>
#include <system_error>

#include <unistd.h>

namespace base
{
  AtomicFile::AtomicFile(std::filesystem::path final_path)
      : destination(std::move(final_path))
      , temporary(destination.string() + ".tmp." + std::to_string(::getpid()))
  {
  }

  AtomicFile::~AtomicFile()
  {
    if (!committed)
      {
        std::error_code ignored;
        std::filesystem::remove(temporary, ignored);
      }
  }

  void AtomicFile::commit()
  {
    std::error_code error;
    std::filesystem::rename(temporary, destination, error);
    if (error)
      throw std::runtime_error("cannot move " + temporary.string() + " to " + destination.string() +
                               ": " + error.message());
    committed = true;
  }

  void write_text_file_atomically(const std::filesystem::path &path,
                                  const std::function<void(std::ostream &)> &write)
  {
    AtomicFile file(path);
    {
      std::ofstream stream(file.temporary_path());
      if (!stream)
        throw std::runtime_error("cannot open " + file.temporary_path().string() + " for writing");
      write(stream);
      stream.close();
      if (!stream)
        throw std::runtime_error("cannot write " + file.temporary_path().string());
    }
    file.commit();
  }
} // namespace base
