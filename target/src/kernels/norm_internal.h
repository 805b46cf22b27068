// Internal kernel of the encoder: layer normalisation of several rows in one call.
#ifndef DPGA_TARGET_KERNELS_NORM_INTERNAL_H
#define DPGA_TARGET_KERNELS_NORM_INTERNAL_H

#include "dpga/dpga.h"

namespace dpga {
namespace kernels {

// For each of `rows` rows of e channels: group_norm_s8(in + r e, 1, e, p, rq, out + r e) with
// p.groups = 1, the same bytes; the rows' statistics first, then channel by channel over all
// rows, so each channel's parameters are set up once per call instead of once per row.
void layer_norm_rows_s8(const int8_t* in, int32_t rows, int32_t e, const NormParams& p, const Requant& rq,
                        int8_t* out);

}  // namespace kernels
}  // namespace dpga

#endif
