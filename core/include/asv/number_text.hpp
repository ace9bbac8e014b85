// The one text form of a double in this project: the shortest decimal that reads back as the same
// double (std::to_chars), e.g. "0.5", "2", "100", "1e-05", "2.0000000000000004"; "inf", "-inf" and
// "nan" for non-finite values. The trace CSV, event texts and error messages use it, so equal values
// always print alike and equal runs give byte-identical files.
#pragma once

#include <string>

namespace asv {

// Appends the text of v to out.
void append_number(std::string& out, double v);
// The text of v.
std::string number_text(double v);

}  // namespace asv
