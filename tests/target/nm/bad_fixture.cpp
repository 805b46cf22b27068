// Deliberately bad code for target_nm_detects_violations: float and double arithmetic (soft-float
// helpers) and heap allocation. Never linked into anything.
float dpga_nm_bad_float(int x) { return static_cast<float>(x) * 0.37f + 1.0f / static_cast<float>(x + 3); }
double dpga_nm_bad_double(double a, double b) { return a / b + static_cast<double>(static_cast<long long>(a)); }
int* dpga_nm_bad_alloc(int n) { return new int[static_cast<unsigned>(n)]; }
void dpga_nm_bad_free(int* p) { delete[] p; }
