/* normal_eqs.c: placeholder until written */
typedef int sbai_placeholder_normal_eqs;
