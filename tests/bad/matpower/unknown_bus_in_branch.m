% expect: freqstudy::import_unknown_bus
% A branch to bus 7, which the bus matrix lacks.
function mpc = small
mpc.version = '2';
mpc.baseMVA = 100;
mpc.bus = [
	1	3	0	0	0	0	1	1	0	230	1	1.1	0.9;
	2	1	50	10	0	0	1	1	0	230	1	1.1	0.9;
];
mpc.gen = [
	1	50	0	100	-100	1	100	1	100	0;
];
mpc.branch = [
	1	7	0.01	0.1	0.02	100	100	100	0	0	1	-360	360;
];
