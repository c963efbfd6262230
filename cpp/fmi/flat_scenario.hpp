//! \file flat_scenario.hpp
//! \brief The scenario resource of an FMU (docs/fmi.md): a flat `name = value` text that
//! auvfunnel.fmi writes from the scenario dict (auvfunnel.files.scenario_to_dict), read here
//! into the C++ Scenario without Python. Not public API (the FMU's own code).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "auvfunnel/closed_loop.hpp"

namespace auvfunnel {
namespace fmi {

//! One line `key = tokens...` (numbers, or one word for names, enums and booleans).
struct FlatEntry {
  std::string key;
  std::vector<std::string> tokens;
  int line = 0;
};

//! A parsed resource: its entries in file order, by key.
class FlatScenario {
 public:
  //! Parses the text; std::invalid_argument naming the line for a malformed one or a repeated
  //! key. Blank lines and lines starting with '#' are skipped.
  static FlatScenario parse(const std::string& text);
  //! True when the key is present.
  bool has(const std::string& key) const { return index_.count(key) != 0; }
  //! The entry of key (std::invalid_argument naming it when absent).
  const FlatEntry& entry(const std::string& key) const;
  //! Element i of a numeric entry (std::invalid_argument when absent or not a number).
  double number(const std::string& key, std::size_t i) const;
  //! Sets element i of a numeric entry (written back as text with 17 significant digits).
  void set_number(const std::string& key, std::size_t i, double value);
  //! The single word of a text entry.
  std::string word(const std::string& key) const;
  //! The scenario of every entry whose key does not start with "fmu.": fields not listed keep
  //! the defaults of Scenario{}. std::invalid_argument naming the field for an unknown key, a
  //! wrong number of values or a value that is not a number (then Scenario::validate()).
  Scenario scenario() const;
  const std::vector<FlatEntry>& entries() const { return entries_; }
  //! The entries as text that parse() reads back to the same entries (a serialized FMU state).
  std::string text() const;

 private:
  std::vector<FlatEntry> entries_;
  std::map<std::string, std::size_t> index_;
};

//! Reads a whole file (std::runtime_error naming the path when it cannot be read).
std::string read_text_file(const std::string& path);

}  // namespace fmi
}  // namespace auvfunnel
