/* tapcell: a compute whose global vector says how it is laid out.  fix tap writes the
   description into its per-tap table's header ("# layout c_ID: ..."), so that a reader
   of the table takes the layout from the file instead of a copy of the numbers. */

#ifndef TAPCELL_DESCRIBED_VECTOR_H
#define TAPCELL_DESCRIBED_VECTOR_H

#include <string>

namespace tapcell {

class DescribedVector {
 public:
  virtual ~DescribedVector() {}
  // 'key value' words, one line, no newline.
  virtual std::string vector_layout() const = 0;
};

}  // namespace tapcell

#endif
